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


if __name__ == "__main__":
  absltest.main()
