"""Failures from the run's own episodes: which episodes enter, in what order, and resume."""

import numpy as np
from absl.testing import absltest

from rlff.failures.own_episodes import OwnFailures


def rollout(rewards, ends=(), falls=(), obs_dim=3, act_dim=2, start=0.0):
  """A [T, 1] rollout whose observations count the steps from `start` (to tell pairs apart)."""
  t = len(rewards)
  steps = start + np.arange(t, dtype=np.float32)
  observation = np.repeat(steps[:, None, None], obs_dim, axis=2)
  action = np.repeat(steps[:, None, None], act_dim, axis=2)
  last = np.zeros((t, 1), np.float32)
  discount = np.ones((t, 1), np.float32)
  last[list(ends) + list(falls), 0] = 1
  discount[list(falls), 0] = 0
  return observation, action, np.asarray(rewards, np.float32)[:, None], discount, last


def buffer(capacity=6, threshold=10.0):
  return OwnFailures(np.full((capacity, 3), -1, np.float32), np.full((capacity, 2), -1,
                                                                     np.float32), 1, threshold)


class OwnFailuresTest(absltest.TestCase):

  def test_an_episode_below_the_threshold_replaces_the_oldest_pairs(self):
    b = buffer()
    metrics = b.add(*rollout([1, 1, 1], ends=[2]))  # Return 3 < 10: a failure.
    np.testing.assert_array_equal(b.observations[:, 0], [0, 1, 2, -1, -1, -1])
    self.assertEqual(metrics["failures/own_share"], 0.5)
    self.assertEqual(metrics["failures/own_episodes"], 1)

  def test_an_episode_that_reaches_the_threshold_stays_out(self):
    b = buffer()
    b.add(*rollout([5, 5, 5], ends=[2]))  # Return 15: not a failure.
    np.testing.assert_array_equal(b.observations[:, 0], [-1] * 6)
    self.assertEqual(b.episodes_seen, 1)

  def test_a_fall_is_a_failure_whatever_its_return(self):
    b = buffer()
    b.add(*rollout([50, 50], falls=[1]))
    np.testing.assert_array_equal(b.observations[:2, 0], [0, 1])

  def test_an_episode_across_rollouts_is_judged_whole(self):
    b = buffer()
    b.add(*rollout([4, 4], start=0))  # 8 so far: not judged yet.
    np.testing.assert_array_equal(b.observations[:, 0], [-1] * 6)
    b.add(*rollout([4, 0], ends=[1], start=2))  # 12 in all: not a failure.
    self.assertEqual((b.episodes_seen, b.episodes_added), (1, 0))
    b.add(*rollout([1, 1, 1, 1], ends=[1, 3], start=10))  # Two short failures in one rollout.
    np.testing.assert_array_equal(b.observations[:4, 0], [10, 11, 12, 13])

  def test_first_in_first_out_and_a_long_episode_keeps_its_last_pairs(self):
    b = buffer(capacity=4)
    b.add(*rollout([0] * 3, ends=[2], start=0))
    b.add(*rollout([0] * 3, ends=[2], start=10))  # Wraps: 10 over slot 3, 11-12 over 0-1.
    np.testing.assert_array_equal(b.observations[:, 0], [11, 12, 2, 10])
    b.add(*rollout([0] * 6, ends=[5], start=20))  # Longer than the buffer: its last 4.
    np.testing.assert_array_equal(np.sort(b.observations[:, 0]), [22, 23, 24, 25])
    self.assertEqual(b.own, 4)

  def test_save_and_restore_continue_exactly(self):
    a, b = buffer(), buffer()
    a.add(*rollout([1, 1], start=0))  # Mid-episode at the save.
    b.restore(a.save())
    for x in (a, b):
      x.add(*rollout([1, 1, 1], ends=[0, 2], start=5))
    np.testing.assert_array_equal(a.observations, b.observations)
    np.testing.assert_array_equal(a.actions, b.actions)
    self.assertEqual((a.head, a.own, a.episodes_added), (b.head, b.own, b.episodes_added))


if __name__ == "__main__":
  absltest.main()
