"""Self-imitation's reference: the run's top K episodes by return, a later one winning a tie,
nothing until one has finished, and state that resumes exactly."""

import numpy as np
from absl.testing import absltest

from rlff.methods.top_episodes import TopEpisodes
from tests.methods.episodic import rollout


def add(top, r):
  return top.add(r.observation, r.executed_action, r.reward, r.discount, r.last)


class TopEpisodesTest(absltest.TestCase):

  def test_nothing_until_an_episode_finishes(self):
    top = TopEpisodes(2, top_k=3)
    self.assertEqual(add(top, rollout(t=3, every=4))["imitation/top_episodes"], 0.0)
    self.assertIsNone(top.reference())

  def test_the_best_k_by_return(self):
    top = TopEpisodes(2, top_k=3)
    metrics = add(top, rollout(t=12, every=4))  # Six episodes, returns 4, 5, 8, 9, 12, 13.
    self.assertEqual([e["return"] for e in top.episodes], [13.0, 12.0, 9.0])
    self.assertEqual((metrics["imitation/top_return_min"], metrics["imitation/top_return_max"]),
                     (9.0, 13.0))
    obs, act = top.reference()
    self.assertEqual((obs.shape[0], act.shape[0]), (12, 12))

  def test_a_tie_goes_to_the_later_episode(self):
    top = TopEpisodes(1, top_k=1)
    r = rollout(t=8, b=1, every=4)
    r.reward[7, 0] = r.reward[3, 0]  # The second episode returns what the first did.
    add(top, r)
    np.testing.assert_array_equal(top.reference()[0].numpy(), r.observation[4:8, 0])

  def test_a_restored_set_is_the_same(self):
    top, other = TopEpisodes(2, top_k=2), TopEpisodes(2, top_k=2)
    add(top, rollout(t=6, every=4))
    other.restore(top.save())
    for s in (top, other):
      add(s, rollout(seed=1, t=6, every=4))
    np.testing.assert_array_equal(top.reference()[0].numpy(), other.reference()[0].numpy())


if __name__ == "__main__":
  absltest.main()
