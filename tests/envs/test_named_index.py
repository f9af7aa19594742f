"""Memoized named indexing reads and writes exactly what dm_control's does."""

import numpy as np
from absl.testing import absltest

from rlff.envs import make_environment
from rlff.envs.suite import load_dm_control


class NamedIndexTest(absltest.TestCase):

  def test_memoized_indexing_matches_dm_control(self):
    for task in ("cheetah-run", "hopper-hop", "humanoid-walk", "walker-walk", "finger-spin"):
      plain = load_dm_control(task, seed=5)
      ours = make_environment(task, seed=5)
      spec = plain.action_spec()
      rng = np.random.default_rng(1)
      expected, got = plain.reset(), ours.reset()
      for t in range(300):
        np.testing.assert_array_equal(got.observation, np.concatenate(
            [np.ravel(v) for v in expected.observation.values()]).astype(np.float32), task)
        self.assertEqual(got.reward, expected.reward, f"{task} step {t}")
        action = rng.uniform(spec.minimum, spec.maximum)
        expected, got = plain.step(action), ours.step(action)

  def test_named_reads_and_writes_reach_the_arrays(self):
    env = make_environment("walker-walk", seed=0)
    physics = env.physics
    physics.named.data.qpos["rooty"] = 0.25
    self.assertEqual(physics.data.qpos[physics.model.name2id("rooty", "joint")], 0.25)
    self.assertEqual(physics.named.data.qpos["rooty"], 0.25)
    self.assertEqual(physics.named.data.qpos[["rooty"]].tolist(), [0.25])  # Unhashable key.
    self.assertEqual(physics.named.data.xpos["torso", "z"], physics.named.data.xpos["torso"][2])
    with self.assertRaises(KeyError):
      physics.named.data.qpos["no-such-joint"]

  def test_keys_with_lists_slices_and_numbers_read_as_dm_control_reads_them(self):
    ours = make_environment("walker-walk", seed=0).physics
    plain = load_dm_control("walker-walk", seed=0).physics
    for physics in (ours, plain):
      physics.data.qpos[:] = np.linspace(-1, 1, physics.data.qpos.size)
      physics.forward()
    keys = [(slice(1, None), ["xx", "xz"]), ["rooty", "rootz"], (slice(1, 3), "x"), 1, True,
            np.int64(2), (1, "z"), slice(None, 2), np.array([1, 2])]
    for field in ("qpos", "xpos", "xmat"):
      for key in keys * 2:  # The second pass reads from the memo.
        try:
          expected = getattr(plain.named.data, field)[key]
        except (KeyError, IndexError, ValueError) as e:
          with self.assertRaises(type(e), msg=f"{field}[{key!r}]"):
            getattr(ours.named.data, field)[key]
          continue
        got = getattr(ours.named.data, field)[key]
        self.assertEqual(np.shape(got), np.shape(expected), f"{field}[{key!r}]")
        np.testing.assert_array_equal(got, expected, f"{field}[{key!r}]")
    with self.assertRaises(IndexError):  # A float is no index, even after 1 was memoized.
      ours.named.data.qpos[1.0]


if __name__ == "__main__":
  absltest.main()
