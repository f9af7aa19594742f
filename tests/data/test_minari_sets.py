"""Minari datasets as rlff's sets: one written locally by Minari's own DataCollector is read,
converted and validated; rlff's sets export to Minari and read back the same; a dataset of
another task, or one that is not there, is refused with one line. Nothing is downloaded."""

import os
from unittest import mock

import numpy as np
from absl.testing import absltest

from rlff.data import minari_sets
from rlff.failures import reference
from rlff.data.sac_experts import gymnasium_view
from rlff.envs import make_environment
from rlff.errors import UserError
from tests.helpers import small_set

TASK = "cartpole-balance"


class MinariTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    root = self.create_tempdir().full_path
    patch = mock.patch.dict(os.environ, {"MINARI_DATASETS_PATH": root})
    patch.start()
    self.addCleanup(patch.stop)
    self.env = make_environment(TASK, 0)

  def test_a_dataset_from_minaris_collector_reads_as_the_steps_it_recorded(self):
    import minari
    collector = minari.DataCollector(gymnasium_view(TASK, 0))
    rng = np.random.default_rng(0)
    recorded = []
    for episode in range(2):
      obs, _ = collector.reset(seed=episode)
      steps = []
      for _ in range(300):  # Cut short: a truncated episode is still an episode.
        action = rng.uniform(-1, 1, 1).astype(np.float32)
        steps.append((obs, action))
        obs, reward, terminated, truncated, _ = collector.step(action)
        steps[-1] += (reward,)
        if terminated or truncated:
          break
      recorded.append(steps)
    collector.create_dataset("test/cartpole/random-v0", algorithm_name="random")
    data = reference.read_set("minari:test/cartpole/random-v0", self.env, TASK)
    self.assertEqual(data.num_episodes, 2)
    flat = [step for steps in recorded for step in steps]
    np.testing.assert_array_equal(data.observations, np.stack([s[0] for s in flat]))
    np.testing.assert_array_equal(data.actions, np.stack([s[1] for s in flat]))
    np.testing.assert_allclose(data.rewards, [s[2] for s in flat], rtol=1e-6)
    self.assertEqual(data.metadata["source"]["kind"], "minari")
    self.assertEqual(data.metadata["observation_layout"], [list(x) for x in self.env.layout])

  def test_an_exported_set_reads_back_the_same(self):
    original = small_set(episodes=2, task=TASK)
    minari_sets.export(original, "rlff/cartpole-balance/random-v0")
    back = reference.read_set("minari:rlff/cartpole-balance/random-v0", self.env, TASK)
    for name in ("observations", "actions", "rewards", "episode_starts"):
      np.testing.assert_array_equal(getattr(back, name), getattr(original, name))
    np.testing.assert_allclose(back.metadata["episode_returns"], original.episode_returns(),
                               rtol=1e-6)
    self.assertEqual(back.metadata["source"]["exported_from"], original.metadata["source"])

  def test_another_task_is_refused_with_one_line(self):
    minari_sets.export(small_set(episodes=1, task=TASK), "rlff/cartpole-balance/one-v0")
    swingup = make_environment("cartpole-swingup", 0)  # The same shapes: the task says no.
    with self.assertRaisesRegex(UserError, "^Minari dataset 'rlff/cartpole-balance/one-v0': "
                                "recorded on task cartpole-balance, not cartpole-swingup$"):
      reference.read_set("minari:rlff/cartpole-balance/one-v0", swingup, "cartpole-swingup")

  def test_a_dataset_of_other_shapes_is_refused_with_one_line(self):
    import minari
    collector = minari.DataCollector(gymnasium_view(TASK, 0))
    collector.reset(seed=0)
    for _ in range(5):
      collector.step(np.zeros(1, np.float32))
    collector.create_dataset("test/cartpole/short-v0", algorithm_name="zeros")
    walker = make_environment("walker-walk", 0)
    with self.assertRaises(UserError) as raised:
      reference.read_set("minari:test/cartpole/short-v0", walker, "walker-walk")
    self.assertIn("observations of shape (5,), walker-walk has (24,)", str(raised.exception))
    self.assertNotIn("\n", str(raised.exception))

  def test_a_missing_dataset_is_one_line(self):
    with self.assertRaisesRegex(UserError, "not in the local Minari root"):
      reference.read_set("minari:nobody/nothing-v0", self.env, TASK)


if __name__ == "__main__":
  absltest.main()
