"""The written-out gradient is autograd's: losses and every parameter's gradient, for each
activation, different policy and value widths, both branches of the clip; shares of a
minibatch add up to the whole; the flat layout round-trips the agent's tensors."""

import numpy as np
import torch
from absl.testing import absltest, parameterized

from rlff.agent import ppo_gradient, ppo_numpy
from tests.agent.test_ppo_numpy import _SETTINGS, _agent, _batch

_LOSS_SETTINGS = (_SETTINGS["clip_eps"], _SETTINGS["value_coef"], _SETTINGS["entropy_coef"])


def _autograd_gradient(agent, batch):
  """The loss of ppo.update on one minibatch (the whole batch), differentiated by torch."""
  obs = agent.normalizer(batch["observation"])
  adv = batch["advantage"]
  adv = (adv - adv.mean()) / (adv.std() + 1e-8)
  ratio = torch.exp(agent.log_prob_normalized(obs, batch["action"]) - batch["log_prob"])
  clipped = torch.clamp(ratio, 1 - _SETTINGS["clip_eps"], 1 + _SETTINGS["clip_eps"])
  policy_loss = torch.max(-adv * ratio, -adv * clipped).mean()
  value_loss = 0.5 * (agent.value_normalized(obs) - batch["return"]).square().mean()
  loss = (policy_loss + _SETTINGS["value_coef"] * value_loss
          - _SETTINGS["entropy_coef"] * agent.entropy(obs))
  agent.zero_grad()
  loss.backward()
  clip_fraction = ((ratio - 1).abs() > _SETTINGS["clip_eps"]).float().mean().item()
  return policy_loss.item(), value_loss.item(), clip_fraction


def _minibatch(agent, batch):
  """The batch as Gradient reads it: feature-major, advantages normalized as ppo.update's."""
  with torch.no_grad():
    obs = agent.normalizer(batch["observation"]).numpy()
  minibatch = ppo_numpy.pack(obs, batch).T.copy()
  adv = minibatch[-2]
  adv[:] = (adv - adv.mean()) / (adv.std(ddof=1) + 1e-8)
  return minibatch


class GradientTest(parameterized.TestCase):

  @parameterized.parameters("tanh", "relu", "elu")
  def test_gradient_and_losses_are_autograds(self, activation):
    agent = _agent(activation)
    batch = _batch(agent)
    policy_loss, value_loss, clip_fraction = _autograd_gradient(agent, batch)
    self.assertGreater(clip_fraction, 0.2)  # Both branches of the min are exercised.

    layout = ppo_gradient.Layout(agent)
    gradient = ppo_gradient.Gradient(layout, ppo_gradient.read_flat(layout, lambda p: p),
                                     _minibatch(agent, batch), activation, *_LOSS_SETTINGS)
    losses = gradient()
    np.testing.assert_allclose(losses, [policy_loss, value_loss], rtol=1e-5)
    for param, tensor in ppo_gradient.write_flat(layout, gradient.grad).items():
      expected = param.grad.numpy()
      np.testing.assert_allclose(tensor.numpy(), expected, rtol=1e-4,
                                 atol=1e-6 * np.abs(expected).max())

  def test_shares_of_a_minibatch_add_up_to_it(self):
    agent = _agent()
    layout = ppo_gradient.Layout(agent)
    value = ppo_gradient.read_flat(layout, lambda p: p)
    minibatch = _minibatch(agent, _batch(agent))
    whole = ppo_gradient.Gradient(layout, value, minibatch, "tanh", *_LOSS_SETTINGS)
    shares = [ppo_gradient.Gradient(layout, value, part, "tanh", *_LOSS_SETTINGS, total=256)
              for part in (minibatch[:, :100], minibatch[:, 100:])]
    losses = [share() for share in shares]
    np.testing.assert_allclose(np.sum(losses, 0), whole(), rtol=1e-5)
    np.testing.assert_allclose(shares[0].grad + shares[1].grad, whole.grad, rtol=1e-4,
                               atol=1e-7)

  def test_the_flat_layout_round_trips_the_agents_tensors(self):
    agent = _agent()
    layout = ppo_gradient.Layout(agent)
    flat = ppo_gradient.read_flat(layout, lambda p: p)
    self.assertEqual(flat.size, sum(p.numel() for p in agent.parameters()))
    tensors = ppo_gradient.write_flat(layout, flat)
    self.assertEqual(set(tensors), set(agent.parameters()))
    for param, tensor in tensors.items():
      torch.testing.assert_close(tensor, param.detach(), rtol=0, atol=0)


if __name__ == "__main__":
  absltest.main()
