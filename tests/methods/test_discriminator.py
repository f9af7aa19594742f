"""The discriminator: it separates two data sets, and label 1 is the current policy."""

import copy
import numpy as np
import torch
from absl.testing import absltest
from ml_collections import ConfigDict

from rlff.methods.discriminator import LOG_EPS, Discriminator, DiscriminatorTrainer


def trainer(gradient_penalty=0.0, seed=0):
  torch.manual_seed(seed)
  config = ConfigDict(dict(learning_rate=3e-3, epochs=1, batch_size=256,
                           gradient_penalty=gradient_penalty))
  return DiscriminatorTrainer(Discriminator(4, 2, (32, 32)), config, seed=seed)


def two_sets(n=1024):
  g = torch.Generator().manual_seed(0)
  policy = (torch.randn(n, 4, generator=g) + 1.5, torch.rand(n, 2, generator=g))
  reference = (torch.randn(n, 4, generator=g) - 1.5, -torch.rand(n, 2, generator=g))
  return policy, reference


class DiscriminatorTest(absltest.TestCase):

  def test_separates_two_clearly_different_sets_with_label_one_on_policy(self):
    for penalty in (0.0, 1.0):
      t = trainer(gradient_penalty=penalty)
      (po, pa), (ro, ra) = two_sets()
      first = t.update(po, pa, ro, ra)
      for _ in range(15):
        metrics = t.update(po, pa, ro, ra)
      self.assertGreater(metrics["disc/accuracy_policy"], 0.95, penalty)
      self.assertGreater(metrics["disc/accuracy_reference"], 0.95, penalty)
      self.assertLess(metrics["disc/loss"], first["disc/loss"])
      d = t.discriminator
      with torch.no_grad():
        self.assertGreater(torch.sigmoid(d.logits(po, pa)).mean().item(), 0.8)   # D high on policy
        self.assertLess(torch.sigmoid(d.logits(ro, ra)).mean().item(), 0.2)      # low on reference

  def test_identical_sets_are_not_separated(self):
    t = trainer()
    (po, pa), _ = two_sets()
    for _ in range(10):
      metrics = t.update(po, pa, po.clone(), pa.clone())
    self.assertAlmostEqual(metrics["disc/loss"], np.log(2), delta=0.05)

  def test_log_d_is_clamped(self):
    d = Discriminator(1, 1, (4,))
    with torch.no_grad():
      for p in d.parameters():
        p.fill_(100.0)
    value = d.log_d(torch.full((3, 1), -10.0), torch.full((3, 1), -10.0))
    self.assertTrue(torch.all(torch.isfinite(value)))
    self.assertAlmostEqual(value.min().item(), np.log(LOG_EPS), places=3)

  def test_state_round_trip(self):
    a, b = trainer(seed=0), trainer(seed=1)
    (po, pa), (ro, ra) = two_sets(256)
    a.update(po, pa, ro, ra)
    b.restore(copy.deepcopy(a.save()))  # As through a checkpoint file.
    ma, mb = a.update(po, pa, ro, ra), b.update(po, pa, ro, ra)
    self.assertEqual(ma, mb)


if __name__ == "__main__":
  absltest.main()
