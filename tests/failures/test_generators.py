"""The failure generators: the paper's random actions, and the margin filter."""

import pathlib

import numpy as np
from absl.testing import absltest
from scipy import stats

from rlff.data import demos
from rlff.failures import generators
from rlff.envs import make_environment
from rlff.errors import UserError
from tests.helpers import small_set

ROOT = pathlib.Path(__file__).resolve().parents[2]
TASK = "cartpole-balance"


class FailureTest(absltest.TestCase):

  def test_random_actions_keep_states_and_are_uniform_in_bounds(self):
    expert = small_set(episodes=3, seed=1)
    made = generators.random_actions(expert, seed=123)
    np.testing.assert_array_equal(made.observations, expert.observations)
    np.testing.assert_array_equal(made.episode_starts, expert.episode_starts)
    self.assertFalse(np.array_equal(made.actions, expert.actions))
    self.assertTrue(np.all(made.actions >= -1.0) and np.all(made.actions <= 1.0))
    # Uniform on [-1, 1]: Kolmogorov-Smirnov against U(-1, 1) with a fixed seed, and moments.
    sample = made.actions.ravel()
    self.assertGreater(stats.kstest(sample, stats.uniform(loc=-1, scale=2).cdf).pvalue, 0.01)
    self.assertAlmostEqual(sample.mean(), 0.0, delta=0.05)
    self.assertAlmostEqual(sample.var(), 1 / 3, delta=0.02)
    self.assertEqual(made.metadata["source"]["kind"], "random_actions")
    self.assertEqual(made.metadata["source"]["from"], expert.metadata["source"])
    again = generators.random_actions(expert, seed=123)
    np.testing.assert_array_equal(again.actions, made.actions)

  def test_random_actions_replay_their_returns(self):
    expert = small_set(episodes=1, seed=2)
    made = generators.random_actions(expert, seed=5)
    env = make_environment(TASK, expert.metadata["episode_seeds"][0])
    env.reset()
    replay = sum(env.step(a).reward for a in made.actions)
    self.assertAlmostEqual(float(made.episode_returns()[0]), replay, places=3)

  def test_margin_filter(self):
    data = small_set(episodes=4)
    data.rewards = data.rewards.copy()
    for i, part in enumerate(data.episode_slices()):
      data.rewards[part] = 0.0
      data.rewards[part.start] = [10.0, 50.0, 30.0, 90.0][i]
    kept = generators.margin_filter(data, margin=0.5, expert_return=100.0)
    np.testing.assert_allclose(kept.episode_returns(), [10.0, 30.0])
    np.testing.assert_array_equal(kept.episode_starts, [0, 1000])
    np.testing.assert_array_equal(kept.observations[1000:], data.observations[2000:3000])
    source = kept.metadata["source"]
    self.assertEqual((source["kept"], source["total"], source["margin"]), (2, 4, 0.5))
    self.assertEqual(kept.metadata["episode_seeds"],
                     [data.metadata["episode_seeds"][0], data.metadata["episode_seeds"][2]])
    with self.assertRaisesRegex(UserError, "margin filter kept no episode"):
      generators.margin_filter(data, margin=0.05, expert_return=100.0)


  def test_random_actions_replay_tolerates_early_termination(self):
    # A Gymnasium expert stand-in: the random policy's episodes on Hopper (they fall early too).
    expert = generators.random_policy("Hopper-v5", 3, seed=1)
    path = demos.save(pathlib.Path(self.create_tempdir().full_path) / "hopper.npz", expert)
    loaded = demos.load(path, make_environment("Hopper-v5", 0), "Hopper-v5")  # Validated.
    self.assertEqual(loaded.metadata["observation_layout"], [["observation", 11]])
    failed = generators.random_actions(loaded, seed=4)
    self.assertEqual(failed.observations.shape, loaded.observations.shape)
    self.assertTrue(np.all(np.abs(failed.actions) <= 1.0))
    lengths = [s.stop - s.start for s in failed.episode_slices()]
    self.assertEqual(lengths, [s.stop - s.start for s in loaded.episode_slices()])
    # Some replays fell before the recorded episode ended: their last steps earn nothing.
    fell = [s for s in failed.episode_slices() if failed.rewards[s.stop - 1] == 0.0]
    self.assertNotEmpty(fell)
    for s in fell:
      self.assertGreater(failed.rewards[s.start], 0.0)  # Alive at first: the healthy bonus.

if __name__ == "__main__":
  absltest.main()
