"""IRCR's credit: zero before any episode has finished, each kept step's target its episode's
min-max normalised return, a model that learns it, and state that resumes exactly."""

import copy

import numpy as np
import torch
from absl.testing import absltest

from rlff.methods.ircr import IrcrCredit
from tests.methods.episodic import ACT, OBS, inputs, method_fields, rollout


def fields(**changes):
  return method_fields("ircr", **changes)


class IrcrTest(absltest.TestCase):

  def test_no_guidance_before_an_episode_has_finished(self):
    credit = IrcrCredit(OBS, ACT, 2, fields(), seed=0)
    np.testing.assert_array_equal(credit.provide(inputs(rollout()))["guidance_reward"], 0.0)

  def test_the_buffer_and_the_heap(self):
    credit = IrcrCredit(OBS, ACT, 2, fields(ircr_recent_episodes=2, ircr_best_episodes=1),
                        seed=0)
    metrics = credit.observe(inputs(rollout(t=12, every=4)))  # Returns 4, 5, 8, 9, 12, 13.
    self.assertEqual([e["return"] for e in credit.kept["recent"]], [12.0, 13.0])
    self.assertEqual([e["return"] for e in credit.kept["best"]], [13.0])
    self.assertEqual(metrics["ircr/episodes"], 2.0)  # The best is one of the recent.

  def test_the_model_learns_each_steps_normalised_return_and_guides_by_it(self):
    torch.manual_seed(0)
    credit = IrcrCredit(OBS, ACT, 1, fields(ircr_updates=400, ircr_learning_rate=3e-3), seed=0)
    r = rollout(t=8, b=1, every=4)
    r.observation[:4] = 1.0   # A poor episode here (return 4),
    r.observation[4:] = -1.0  # a good one there (return 8).
    credit.observe(inputs(r))
    guidance = credit.provide(inputs(r))["guidance_reward"]
    np.testing.assert_allclose(guidance[:4, 0], 0.0, atol=0.05)
    np.testing.assert_allclose(guidance[4:, 0], 1.0, atol=0.05)
    self.assertTrue(((guidance >= 0) & (guidance <= 1)).all())

  def test_a_restored_credit_is_the_same(self):
    a, b = IrcrCredit(OBS, ACT, 2, fields(), seed=0), IrcrCredit(OBS, ACT, 2, fields(), seed=5)
    a.observe(inputs(rollout(t=6, every=4)))
    b.restore(copy.deepcopy(a.save()))  # As a checkpoint round trip copies it.
    nxt = inputs(rollout(seed=1, t=6, every=4))
    self.assertEqual(a.observe(nxt), b.observe(nxt))
    np.testing.assert_array_equal(a.provide(nxt)["guidance_reward"],
                                  b.provide(nxt)["guidance_reward"])


if __name__ == "__main__":
  absltest.main()
