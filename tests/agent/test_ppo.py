"""The return scaler and the PPO update."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent import ppo
from rlff.agent.networks import Agent


class ReturnScalerTest(absltest.TestCase):

  def test_divides_by_std_of_discounted_returns(self):
    scaler = ppo.ReturnScaler(num_envs=1, gamma=0.5)
    reward = np.array([[1.0], [1.0], [1.0]])
    last = np.array([[0.0], [1.0], [0.0]])
    returns = np.array([1.0, 1.5, 1.0])  # reset after the second step
    scaled = scaler(reward, last)
    count = 1e-4 + 3
    mean = returns.mean() * 3 / count
    var = (1e-4 + returns.var() * 3 + returns.mean()**2 * 1e-4 * 3 / count) / count
    self.assertAlmostEqual(scaler.moments.mean, mean)
    np.testing.assert_allclose(scaled[:, 0], 1.0 / np.sqrt(var + 1e-8), rtol=1e-6)

  def test_state_round_trip(self):
    a = ppo.ReturnScaler(2, 0.99)
    a(np.ones((5, 2)), np.zeros((5, 2)))
    b = ppo.ReturnScaler(2, 0.99)
    b.restore(a.save())
    x = np.random.default_rng(1).normal(size=(4, 2))
    np.testing.assert_array_equal(a(x, np.zeros((4, 2))), b(x, np.zeros((4, 2))))


def _update(agent, batch, epochs=4):
  return ppo.update(agent, torch.optim.Adam(agent.parameters(), lr=1e-2), batch, epochs=epochs,
                    num_minibatches=4, clip_eps=0.2, value_coef=0.5, entropy_coef=0.01,
                    max_grad_norm=0.5, generator=torch.Generator().manual_seed(0))


def _batch(agent, n=256):
  obs = torch.randn(n, 3)
  with torch.no_grad():
    dist = agent.distribution(obs)
    action = dist.sample()
    log_prob = dist.log_prob(action).sum(-1)
  return {"observation": obs, "action": action, "log_prob": log_prob,
          "advantage": action[:, 0].clone(),  # Larger actions are better.
          "return": obs[:, 0] * 2.0}


class UpdateTest(absltest.TestCase):

  def test_update_moves_the_policy_toward_positive_advantages(self):
    torch.manual_seed(0)
    agent = Agent(3, 1, (16,), (16,))
    batch = _batch(agent)
    metrics = _update(agent, batch)
    with torch.no_grad():
      self.assertGreater(agent.distribution(batch["observation"]).mean.mean().item(), 0.05)
    self.assertGreater(metrics["ppo/clip_fraction"], 0.0)
    self.assertGreaterEqual(metrics["ppo/approx_kl"], 0.0)

  def test_value_loss_decreases(self):
    torch.manual_seed(0)
    agent = Agent(3, 1, (16,), (32,))
    batch = _batch(agent, 512)
    first = _update(agent, batch, epochs=1)["loss/value"]
    for _ in range(5):
      last = _update(agent, batch, epochs=4)["loss/value"]
    self.assertLess(last, 0.5 * first)

  def test_log_prob_and_entropy_match_torch_distributions(self):
    agent = Agent(3, 2, (8,), (8,), init_log_std=-0.4)
    obs, action = torch.randn(5, 3), torch.randn(5, 2)
    dist = agent.distribution(obs)
    torch.testing.assert_close(agent.log_prob_normalized(agent.normalizer(obs), action),
                               dist.log_prob(action).sum(-1))
    torch.testing.assert_close(agent.entropy(), dist.entropy().sum(-1)[0])


if __name__ == "__main__":
  absltest.main()
