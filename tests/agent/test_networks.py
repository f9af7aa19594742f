"""The observation normalizer, the agent's policy variables and its numpy policy."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.networks import Agent, RunningNormalizer


class NormalizerTest(absltest.TestCase):

  def test_matches_numpy_over_batches(self):
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, 2.0, size=(5, 100, 4))
    norm = RunningNormalizer(4)
    for chunk in data:
      norm.update(torch.from_numpy(chunk))
    flat = data.reshape(-1, 4)
    np.testing.assert_allclose(norm.mean.numpy(), flat.mean(0), rtol=1e-6)
    np.testing.assert_allclose(norm.std.numpy(), flat.std(0), rtol=1e-5)
    x = torch.tensor(flat[:3], dtype=torch.float32)
    np.testing.assert_allclose(norm(x).numpy(), (flat[:3] - flat.mean(0)) / flat.std(0),
                               rtol=1e-4, atol=1e-5)

  def test_disabled_is_the_identity(self):
    norm = RunningNormalizer(3, enabled=False)
    norm.update(torch.randn(100, 3) * 5 + 2)
    x = torch.tensor([[40.0, -25.0, 0.5]])  # Beyond the enabled normalizer's clip of 10.
    torch.testing.assert_close(norm(x), x, rtol=0, atol=0)


class AgentTest(absltest.TestCase):

  def test_policy_variables_round_trip(self):
    a, b = Agent(5, 2, (8,), (8,)), Agent(5, 2, (8,), (8,))
    a.normalizer.update(torch.randn(50, 5) * 3 + 1)
    with torch.no_grad():
      a.log_std.fill_(-0.3)
    b.load_policy_variables(a.policy_variables())
    x = torch.randn(7, 5)
    torch.testing.assert_close(a.distribution(x).mean, b.distribution(x).mean)
    torch.testing.assert_close(a.distribution(x).stddev, b.distribution(x).stddev)
    with self.assertRaises(ValueError):
      b.load_policy_variables(np.zeros(3, np.float32))


  def test_numpy_policy_matches_torch(self):
    for activation in ("tanh", "relu", "elu"):
      agent = Agent(6, 3, (16, 8), (4,), activation=activation, init_log_std=-0.7)
      agent.normalizer.update(torch.randn(64, 6) * 4 - 2)
      policy = agent.numpy_policy()
      policy.load(agent.policy_variables())
      obs = torch.randn(10, 6) * 5
      with torch.no_grad():
        expected = agent.distribution(obs)
      np.testing.assert_allclose(policy.mean(obs.numpy()), expected.mean.numpy(), rtol=1e-5,
                                 atol=1e-6, err_msg=activation)
      np.testing.assert_allclose(np.exp(policy.log_std), expected.stddev[0].numpy(), rtol=1e-6)


class StateDependentStdTest(absltest.TestCase):

  def agent(self):
    torch.manual_seed(1)
    agent = Agent(6, 3, (16,), (4,), init_log_std=-0.5, state_dependent_std=True)
    agent.normalizer.update(torch.randn(64, 6) * 4 - 2)
    with torch.no_grad():  # A head far from its start, so the std differs across states.
      agent.policy_mean[-1].weight.mul_(300.0)
    return agent

  def test_std_depends_on_the_state_within_bounds(self):
    agent = self.agent()
    with torch.no_grad():
      log_std = agent.distribution(torch.randn(200, 6) * 5).stddev.log()
    self.assertGreater(float(log_std.std(0).min()), 0.1)
    self.assertGreaterEqual(float(log_std.min()), Agent.LOG_STD_MIN - 1e-6)
    self.assertLessEqual(float(log_std.max()), Agent.LOG_STD_MAX + 1e-6)

  def test_starts_at_the_initial_std(self):
    agent = Agent(6, 3, (16,), (4,), init_log_std=-0.5, state_dependent_std=True)
    with torch.no_grad():
      std = agent.distribution(torch.randn(50, 6)).stddev
    np.testing.assert_allclose(std.log().numpy(), -0.5, atol=0.05)

  def test_numpy_policy_matches_torch(self):
    agent = self.agent()
    policy = agent.numpy_policy()
    policy.load(agent.policy_variables())
    obs = torch.randn(10, 6) * 5
    with torch.no_grad():
      expected = agent.distribution(obs)
    mean, log_std = policy.mean_log_std(obs.numpy())
    np.testing.assert_allclose(mean, expected.mean.numpy(), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(policy.mean(obs.numpy()), mean, rtol=0, atol=0)
    np.testing.assert_allclose(np.exp(log_std), expected.stddev.numpy(), rtol=1e-5)

  def test_log_prob_and_entropy_match_torch_distributions(self):
    agent = self.agent()
    obs, action = torch.randn(5, 6), torch.randn(5, 3)
    with torch.no_grad():
      dist, norm_obs = agent.distribution(obs), agent.normalizer(obs)
      torch.testing.assert_close(agent.log_prob_normalized(norm_obs, action),
                                 dist.log_prob(action).sum(-1))
      torch.testing.assert_close(agent.entropy(norm_obs), dist.entropy().sum(-1).mean())
    with self.assertRaisesRegex(ValueError, "needs the observations"):
      agent.entropy()


if __name__ == "__main__":
  absltest.main()
