"""The eager step a method's networks take: it descends, clips where told, and hands back what
the loss returns, detached; the compiled step (tests/agent/test_compiled_step.py) matches it."""

import torch
from absl.testing import absltest
from torch import nn

from rlff.agent import adam_step


def _quadratic(net, x, target):
  return (net(x).squeeze(-1) - target).square().mean()


def _with_terms(net, x, target):
  error = net(x).squeeze(-1) - target
  return error.square().mean(), (error.mean(), error.abs().max())


class AdamStepTest(absltest.TestCase):

  def setUp(self):
    torch.manual_seed(0)
    self.net = nn.Linear(3, 1)
    self.x, self.target = torch.randn(64, 3), torch.randn(64)

  def test_it_descends_and_returns_the_loss_detached(self):
    step = adam_step.eager(_quadratic)
    optimizer = torch.optim.Adam(self.net.parameters(), lr=1e-2)
    first = step(self.net, optimizer, self.x, self.target)
    for _ in range(100):
      last = step(self.net, optimizer, self.x, self.target)
    self.assertFalse(first.requires_grad)
    self.assertLess(float(last), float(first))

  def test_a_loss_with_terms_gets_them_back_detached(self):
    optimizer = torch.optim.Adam(self.net.parameters(), lr=1e-2)
    value, terms = adam_step.eager(_with_terms)(self.net, optimizer, self.x, self.target)
    self.assertLen(terms, 2)
    self.assertFalse(any(t.requires_grad for t in (value, *terms)))

  def test_the_clip_bounds_the_gradient_it_steps_on(self):
    """With plain SGD the step is the gradient itself: clipped to norm 1e-3, it moves the
    weights by exactly lr x that norm."""
    before = [p.detach().clone() for p in self.net.parameters()]
    optimizer = torch.optim.SGD(self.net.parameters(), lr=1.0)
    adam_step.eager(_quadratic, max_grad_norm=1e-3)(self.net, optimizer, self.x, 100 + self.target)
    moved = torch.linalg.vector_norm(torch.cat([(p.detach() - b).flatten()
                                                for p, b in zip(self.net.parameters(), before)]))
    self.assertAlmostEqual(float(moved), 1e-3, places=6)


if __name__ == "__main__":
  absltest.main()
