"""The one-by-one batch: the stacks' own steps, episodes reset at once, states per environment."""

import numpy as np
from absl.testing import absltest

from rlff.envs import EnvironmentBatch, FlattenObservation, SparseReward
from tests.fakes import FakeEnvironment


def _batch(seeds=(1, 2), length=4, terminate_at=None):
  return EnvironmentBatch([FlattenObservation(SparseReward(
      FakeEnvironment(length, seed, terminate_at), alpha=2)) for seed in seeds])


class EnvironmentBatchTest(absltest.TestCase):

  def test_steps_every_environment_and_resets_finished_ones(self):
    batch = _batch()
    first = batch.reset()
    self.assertEqual(first.shape, (2, 5))
    steps = [batch.step(np.zeros((2, 1), np.float32)) for _ in range(4)]
    np.testing.assert_array_equal([s.last.tolist() for s in steps],
                                  [[False] * 2] * 3 + [[True] * 2])
    end = steps[-1]
    np.testing.assert_array_equal(end.next_observation[:, -1], [-4, -4])  # The final one,
    np.testing.assert_array_equal(end.observation[:, -1], [0, 0])         # then the reset's.
    np.testing.assert_array_equal(end.discount, [1, 1])  # A time limit.
    self.assertEqual(end.reward.dtype, np.float64)
    dense = sum(s.dense_reward for s in steps)
    np.testing.assert_allclose(sum(s.reward for s in steps), dense)  # accumulate: all delivered.

  def test_termination_has_discount_zero(self):
    batch = _batch(length=5, terminate_at=2)
    batch.reset()
    batch.step(np.zeros((2, 1), np.float32))
    end = batch.step(np.zeros((2, 1), np.float32))
    np.testing.assert_array_equal(end.last, [True, True])
    np.testing.assert_array_equal(end.discount, [0, 0])

  def test_state_is_the_environments_states(self):
    batch = _batch()
    batch.reset()
    batch.step(np.zeros((2, 1), np.float32))
    states = batch.save()
    self.assertLen(states, 2)
    self.assertEqual(states[0], batch.envs[0].save())
    with self.assertRaises(ValueError):
      batch.restore(states[:1])

  def test_needs_an_environment(self):
    with self.assertRaisesRegex(ValueError, "at least one"):
      EnvironmentBatch([])


if __name__ == "__main__":
  absltest.main()
