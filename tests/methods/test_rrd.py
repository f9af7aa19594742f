"""RRD's reward model: zero before any episode has finished, fitted so that its mean over an
episode's random steps is the episode's return over its length, and state that resumes."""

import copy

import numpy as np
import torch
from absl.testing import absltest

from rlff.methods.rrd import ReturnDecomposition
from tests.methods.episodic import ACT, OBS, inputs, method_fields, rollout


def fields(**changes):
  return method_fields("rrd", **changes)


class RrdTest(absltest.TestCase):

  def test_no_learned_reward_before_an_episode_has_finished(self):
    model = ReturnDecomposition(OBS, ACT, 2, fields(), seed=0)
    np.testing.assert_array_equal(model.provide(inputs(rollout()))["model_reward"], 0.0)

  def test_it_decomposes_each_return_over_the_episodes_steps(self):
    torch.manual_seed(0)
    model = ReturnDecomposition(OBS, ACT, 1, fields(rrd_updates=400, rrd_learning_rate=3e-3,
                                                    rrd_batch_episodes=4), seed=0)
    r = rollout(t=8, b=1, every=4)  # Returns 4 and 8 over 4 steps: 1 and 2 a step.
    r.observation[:4], r.observation[4:] = 1.0, -1.0
    metrics = model.observe(inputs(r))
    self.assertEqual(model.episodes[0]["target"], 1.0)
    self.assertLess(metrics["loss/rrd"], 1.0)
    learned = model.provide(inputs(r))["model_reward"][:, 0]
    np.testing.assert_allclose([learned[:4].mean(), learned[4:].mean()], [1.0, 2.0], atol=0.05)

  def test_a_restored_model_is_the_same(self):
    a = ReturnDecomposition(OBS, ACT, 2, fields(), seed=0)
    b = ReturnDecomposition(OBS, ACT, 2, fields(), seed=4)
    a.observe(inputs(rollout(t=6, every=4)))
    b.restore(copy.deepcopy(a.save()))  # As a checkpoint round trip copies it.
    nxt = inputs(rollout(seed=1, t=6, every=4))
    self.assertEqual(a.observe(nxt), b.observe(nxt))
    np.testing.assert_array_equal(a.provide(nxt)["model_reward"], b.provide(nxt)["model_reward"])


if __name__ == "__main__":
  absltest.main()
