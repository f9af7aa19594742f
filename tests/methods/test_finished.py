"""Episodes as they finish: joined across rollouts, in the order they end, saved mid-episode."""

import numpy as np
from absl.testing import absltest

from rlff.methods.finished import EpisodeTracker, discounted_returns


def chunk(start, t, b):
  return np.arange(start, start + t * b, dtype=np.float32).reshape(t, b)


class EpisodeTrackerTest(absltest.TestCase):

  def test_an_episode_is_joined_across_rollouts_and_returned_when_it_ends(self):
    tracker = EpisodeTracker(2, ("reward",))
    first = np.zeros((3, 2))
    first[1, 1] = 1  # Env 1 ends at step 1.
    done = tracker.add(first, reward=chunk(0, 3, 2))
    self.assertEqual([e["reward"].tolist() for e in done], [[1.0, 3.0]])
    second = np.zeros((2, 2))
    second[0, 0] = 1  # Env 0 ends at the first step of the next rollout.
    done = tracker.add(second, reward=chunk(10, 2, 2))
    self.assertEqual([e["reward"].tolist() for e in done], [[0.0, 2.0, 4.0, 10.0]])
    self.assertEqual(tracker.partial[1]["reward"][0].tolist(), [5.0])  # Env 1's next one.

  def test_it_keeps_copies_not_views_of_the_runtimes_buffer(self):
    tracker = EpisodeTracker(1, ("x",))
    buffer = chunk(0, 2, 1)
    tracker.add(np.zeros((2, 1)), x=buffer)
    buffer[...] = -1.0  # The next collect writes the same buffer.
    (episode,) = tracker.add(np.array([[1.0]]), x=np.array([[7.0]], np.float32))
    self.assertEqual(episode["x"].tolist(), [0.0, 1.0, 7.0])

  def test_a_restored_tracker_finishes_its_episodes_as_the_original(self):
    a, b = EpisodeTracker(1, ("x",)), EpisodeTracker(1, ("x",))
    a.add(np.zeros((2, 1)), x=chunk(0, 2, 1))
    b.restore(a.save())
    last = np.array([[0.0], [1.0]])
    self.assertEqual([e["x"].tolist() for e in a.add(last, x=chunk(5, 2, 1))],
                     [e["x"].tolist() for e in b.add(last, x=chunk(5, 2, 1))])

  def test_discounted_returns_by_hand(self):
    np.testing.assert_allclose(discounted_returns(np.array([1.0, 0.0, 2.0]), 0.5, 4.0),
                               [1 + 0.5 * (0 + 0.5 * (2 + 0.5 * 4)), 0.5 * (2 + 0.5 * 4),
                                2 + 0.5 * 4])


if __name__ == "__main__":
  absltest.main()
