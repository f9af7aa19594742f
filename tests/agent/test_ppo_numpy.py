"""The numpy update is ppo.update: whole updates against ppo.update, and the optimizer state
it leaves against torch's (its gradient against autograd: test_ppo_gradient.py)."""

import copy

import torch
from absl.testing import absltest

from rlff.agent import ppo, ppo_numpy
from rlff.agent.networks import Agent

_SETTINGS = dict(clip_eps=0.2, value_coef=0.5, entropy_coef=0.01, max_grad_norm=0.5)


def _agent(activation="tanh"):
  torch.manual_seed(0)
  # Different widths and depths for the policy and the value: the first layers share one matrix.
  agent = Agent(3, 2, (8, 6), (5,), activation=activation, init_log_std=-0.3)
  agent.normalizer.update(torch.randn(64, 3) * 2 + 1)
  return agent


def _batch(agent, n=256):
  """Actions from a wider policy, so many ratios are clipped on both sides."""
  obs = torch.randn(n, 3) * 2 + 1
  with torch.no_grad():
    dist = agent.distribution(obs)
    action = dist.mean + 1.5 * dist.stddev * torch.randn_like(dist.mean)
    log_prob = dist.log_prob(action).sum(-1) + 0.3 * torch.randn(n)
  return {"observation": obs, "action": action, "log_prob": log_prob,
          "advantage": torch.randn(n), "return": torch.randn(n) + obs[:, 0]}


class UpdateTest(absltest.TestCase):

  def _both(self, agent, batch, epochs=3):
    """(agent, optimizer, metrics) after the same update by ppo.update and by the numpy one."""
    out = []
    for update in (ppo.update, ppo_numpy.update):
      a = copy.deepcopy(agent)
      optimizer = torch.optim.Adam(a.parameters(), lr=3e-3, eps=1e-5, fused=True)
      metrics = update(a, optimizer, batch, epochs=epochs, num_minibatches=4,
                       generator=torch.Generator().manual_seed(0), **_SETTINGS)
      out.append((a, optimizer, metrics))
    return out

  def test_the_same_update_as_ppo_update(self):
    agent = _agent()
    batch = _batch(agent)
    (a, opt_a, metrics_a), (b, opt_b, metrics_b) = self._both(agent, batch)
    moved = max((p - q).abs().max().item() for p, q in zip(agent.parameters(), a.parameters()))
    self.assertGreater(moved, 1e-2)
    for (name, p), q in zip(a.named_parameters(), b.parameters()):
      torch.testing.assert_close(q, p, rtol=1e-4, atol=1e-5, msg=name)
      for key in ("exp_avg", "exp_avg_sq"):
        torch.testing.assert_close(opt_b.state[q][key], opt_a.state[p][key], rtol=1e-3,
                                   atol=1e-7, msg=f"{name} {key}")
      self.assertEqual(float(opt_b.state[q]["step"]), float(opt_a.state[p]["step"]))
    self.assertEqual(metrics_a.keys(), metrics_b.keys())
    for key in metrics_a:
      self.assertAlmostEqual(metrics_a[key], metrics_b[key], places=4, msg=key)

  def test_torch_continues_from_the_state_it_leaves(self):
    agent = _agent()
    batch = _batch(agent)
    (a, opt_a, _), (b, opt_b, _) = self._both(agent, batch, epochs=1)
    for model, optimizer in ((a, opt_a), (b, opt_b)):
      ppo.update(model, optimizer, batch, epochs=1, num_minibatches=4,
                 generator=torch.Generator().manual_seed(1), **_SETTINGS)
    for p, q in zip(a.parameters(), b.parameters()):
      torch.testing.assert_close(q, p, rtol=1e-4, atol=1e-5)

  def test_a_state_dependent_std_is_refused(self):
    agent = Agent(3, 2, (8,), (8,), state_dependent_std=True)
    with self.assertRaisesRegex(ValueError, "state_dependent_std"):
      ppo_numpy.update(agent, torch.optim.Adam(agent.parameters()), _batch(agent), epochs=1,
                       num_minibatches=1, generator=torch.Generator(), **_SETTINGS)


if __name__ == "__main__":
  absltest.main()
