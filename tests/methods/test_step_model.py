"""The small model of a step that ircr and rrd fit: it learns, and it saves and restores whole."""

import torch
from absl.testing import absltest

from rlff.methods import step_model
from rlff.methods.step_model import StepModel


class StepModelTest(absltest.TestCase):

  def test_it_fits_a_target_and_restores_to_the_same_predictions(self):
    torch.manual_seed(0)
    model = StepModel(2, 1, (16,), 1e-2, seed=0)
    obs, act = torch.randn(32, 2), torch.randn(32, 1)
    target = obs[:, 0] - act[:, 0]
    step = model.stepper(lambda net, o, a, t: (step_model.of(net, o, a) - t).square().mean())
    first = step(obs, act, target)
    for _ in range(200):
      last = step(obs, act, target)
    self.assertLess(last, first / 10)
    other = StepModel(2, 1, (16,), 1e-2, seed=1)
    other.restore(model.save())
    self.assertTrue((other.predict(obs, act) == model.predict(obs, act)).all())


if __name__ == "__main__":
  absltest.main()
