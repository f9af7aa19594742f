"""Demonstration files, their validation, the failure generators and launch/collect_demos.py."""

import json
import pathlib
import subprocess
import sys

import numpy as np
from absl.testing import absltest, parameterized
from scipy import stats

from rlff import demos, failures, reference
from rlff.envs import make_environment
from rlff.errors import UserError
from rlff.experiment import train
from tests.helpers import tiny_config

ROOT = pathlib.Path(__file__).resolve().parents[1]
TASK = "cartpole-balance"


def small_set(episodes=2, seed=0):
  return failures.random_policy(TASK, episodes, seed)


def write_npz(path, **arrays):
  np.savez(path, **arrays)
  return path


class FormatTest(parameterized.TestCase):

  def setUp(self):
    super().setUp()
    self.dir = pathlib.Path(self.create_tempdir().full_path)
    self.env = make_environment(TASK, 0)
    self.path = demos.save(self.dir / "set.npz", small_set())

  def arrays(self):
    with np.load(self.path, allow_pickle=False) as data:
      return {k: data[k] for k in data.files}

  def test_round_trip(self):
    original = small_set()
    loaded = demos.load(self.path, self.env, TASK)
    np.testing.assert_array_equal(loaded.observations, original.observations)
    np.testing.assert_array_equal(loaded.actions, original.actions)
    np.testing.assert_array_equal(loaded.rewards, original.rewards)
    np.testing.assert_array_equal(loaded.episode_starts, [0, 1000])
    meta = loaded.metadata
    self.assertEqual((meta["domain"], meta["task"]), ("cartpole", "balance"))
    self.assertEqual(meta["observation_layout"], [["position", 3], ["velocity", 2]])
    self.assertEqual(meta["source"], {"kind": "random_policy", "seed": 0})
    np.testing.assert_allclose(meta["episode_returns"], loaded.episode_returns(), rtol=1e-6)
    self.assertLen(meta["episode_seeds"], 2)

  def test_save_is_atomic_and_leaves_no_temporary(self):
    self.assertEqual(sorted(p.name for p in self.dir.iterdir()), ["set.npz"])

  def broken(self, **changes):
    arrays = self.arrays()
    metadata = json.loads(str(arrays.pop("metadata")))
    meta_changes = changes.pop("metadata", {})
    metadata.update(meta_changes)
    arrays.update(changes)
    arrays["metadata"] = np.array(json.dumps(metadata))
    return write_npz(self.dir / "broken.npz", **{k: v for k, v in arrays.items() if v is not None})

  @parameterized.named_parameters(
      ("nan", lambda a: {"observations": np.where(np.arange(a["observations"].size).reshape(a["observations"].shape) == 7, np.nan, a["observations"]).astype(np.float32)}, "observations contain NaN"),
      ("empty", lambda a: {"observations": a["observations"][:0], "actions": a["actions"][:0], "rewards": a["rewards"][:0], "episode_starts": a["episode_starts"][:0]}, "empty: no steps"),
      ("length", lambda a: {"actions": a["actions"][:-1]}, "length mismatch: 2000 observations, 1999 actions"),
      ("dtype", lambda a: {"actions": a["actions"].astype(np.float64)}, "actions have dtype float64, expected float32"),
      ("starts", lambda a: {"episode_starts": np.array([0, 2500])}, "episode_starts must start at 0 and increase strictly"),
      ("missing", lambda a: {"rewards": None}, "not a demonstration file: missing rewards"),
      ("returns", lambda a: {"metadata": {"episode_returns": [1.0]}}, "metadata has 1 episode returns for 2 episodes"),
      ("version", lambda a: {"metadata": {"format_version": 9}}, "format_version 9"),
      ("layout", lambda a: {"metadata": {"observation_layout": [["position", 4]]}}, "observation_layout sums to 4"),
  )
  def test_invalid_files(self, change, message):
    path = self.broken(**change(self.arrays()))
    with self.assertRaisesRegex(UserError, f"^{path}: {message}"):
      demos.load(path)

  def test_wrong_task(self):
    with self.assertRaisesRegex(UserError, "recorded on task cartpole-balance, not cartpole-swingup"):
      demos.load(self.path, make_environment("cartpole-swingup", 0), "cartpole-swingup")

  def test_wrong_observation_layout(self):
    with self.assertRaisesRegex(UserError, "recorded on task cartpole-balance, not walker-walk"):
      demos.load(self.path, make_environment("walker-walk", 0), "walker-walk")
    path = self.broken(metadata={"domain": "walker", "task": "walk"})
    with self.assertRaisesRegex(UserError, "observation layout .* does not match walker-walk"):
      demos.load(path, make_environment("walker-walk", 0), "walker-walk")

  def test_wrong_action_bounds(self):
    path = self.broken(metadata={"action_bounds": {"minimum": [-2.0], "maximum": [2.0]}})
    with self.assertRaisesRegex(UserError, "action bounds .* do not match cartpole-balance"):
      demos.load(path, self.env, TASK)

  def test_truncated_and_corrupt_files(self):
    data = self.path.read_bytes()
    truncated = self.dir / "truncated.npz"
    truncated.write_bytes(data[:len(data) // 2])
    with self.assertRaisesRegex(UserError, f"^{truncated}: unreadable or corrupt file"):
      demos.load(truncated)
    garbage = self.dir / "garbage.npz"
    garbage.write_bytes(b"\x00" * 100)
    with self.assertRaisesRegex(UserError, f"^{garbage}: unreadable or corrupt file"):
      demos.load(garbage)

  def test_pickled_arrays_are_refused(self):
    arrays = self.arrays()
    arrays["metadata"] = np.array([{"evil": 1}], dtype=object)
    path = write_npz(self.dir / "pickled.npz", **arrays)
    with self.assertRaisesRegex(UserError, "unreadable or corrupt file"):
      demos.load(path)

  def test_not_json_metadata(self):
    arrays = self.arrays()
    arrays["metadata"] = np.array("{not json")
    path = write_npz(self.dir / "nojson.npz", **arrays)
    with self.assertRaisesRegex(UserError, "metadata is not valid JSON"):
      demos.load(path)

  def test_missing_file(self):
    with self.assertRaisesRegex(UserError, "no such file"):
      demos.load(self.dir / "absent.npz")

  def test_errors_are_one_line(self):
    for path in (self.dir / "absent.npz",):
      try:
        demos.load(path)
      except UserError as e:
        self.assertNotIn("\n", str(e))


class FailureTest(absltest.TestCase):

  def test_random_actions_keep_states_and_are_uniform_in_bounds(self):
    expert = small_set(episodes=3, seed=1)
    made = failures.random_actions(expert, seed=123)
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
    again = failures.random_actions(expert, seed=123)
    np.testing.assert_array_equal(again.actions, made.actions)

  def test_random_actions_replay_their_returns(self):
    expert = small_set(episodes=1, seed=2)
    made = failures.random_actions(expert, seed=5)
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
    kept = failures.margin_filter(data, margin=0.5, expert_return=100.0)
    np.testing.assert_allclose(kept.episode_returns(), [10.0, 30.0])
    np.testing.assert_array_equal(kept.episode_starts, [0, 1000])
    np.testing.assert_array_equal(kept.observations[1000:], data.observations[2000:3000])
    source = kept.metadata["source"]
    self.assertEqual((source["kept"], source["total"], source["margin"]), (2, 4, 0.5))
    self.assertEqual(kept.metadata["episode_seeds"],
                     [data.metadata["episode_seeds"][0], data.metadata["episode_seeds"][2]])
    with self.assertRaisesRegex(UserError, "margin filter kept no episode"):
      failures.margin_filter(data, margin=0.05, expert_return=100.0)


class ReferenceTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    self.dir = pathlib.Path(self.create_tempdir().full_path)
    self.expert = demos.save(self.dir / "expert.npz", small_set(episodes=2, seed=4))

  def config(self, **overrides):
    return tiny_config(**{"demos.path": str(self.expert), **overrides})

  def test_derived_failures_are_seeded(self):
    a = reference.failed_experiences(self.config(**{"failures.seed": 1}))
    b = reference.failed_experiences(self.config(**{"failures.seed": 1}))
    c = reference.failed_experiences(self.config(**{"failures.seed": 2}))
    np.testing.assert_array_equal(a.actions, b.actions)
    self.assertFalse(np.array_equal(a.actions, c.actions))
    self.assertEqual(a.metadata["source"]["kind"], "random_actions")
    np.testing.assert_array_equal(a.observations, demos.load(self.expert).observations)

  def test_random_policy_generator_and_margin(self):
    config = self.config(**{"failures.generator": "random_policy", "failures.margin": 10.0})
    data = reference.failed_experiences(config)
    self.assertEqual(data.metadata["source"]["kind"], "random_policy")
    self.assertEqual(data.metadata["source"]["total"], 2)

  def test_failure_file_for_another_task_fails_before_training(self):
    other = demos.save(self.dir / "other.npz", failures.random_policy("cartpole-swingup", 1, 0))
    with self.assertRaisesRegex(UserError, "recorded on task cartpole-swingup, not cartpole-balance"):
      reference.failed_experiences(self.config(**{"failures.path": str(other)}))

  def test_no_shipped_set(self):
    with self.assertRaisesRegex(UserError, "no expert demonstrations ship for cartpole-balance"):
      reference.expert_demonstrations(tiny_config())

  def test_bad_generator_is_a_config_error(self):
    with self.assertRaisesRegex(UserError, "failures.generator must be one of random_actions"):
      tiny_config(**{"failures.generator": "noisy_expert"})


class CollectDemosTest(absltest.TestCase):

  def test_collect_from_a_tiny_run(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False)
    out = pathlib.Path(self.create_tempdir().full_path) / "expert.npz"
    command = [sys.executable, str(ROOT / "launch" / "collect_demos.py"), f"--run_dir={run_dir}",
               "--episodes=2", f"--out={out}"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertIn("2 episodes", result.stdout)
    data = demos.load(out, make_environment(TASK, 0), TASK)
    self.assertEqual(data.num_episodes, 2)
    source = data.metadata["source"]
    self.assertEqual(source["kind"], "expert")
    self.assertEqual(source["run_dir"], run_dir)
    self.assertTrue(source["checkpoint"].endswith("best.pt"))
    self.assertIsNotNone(source["step"])
    # Deterministic: the policy mean, so a second collection is identical.
    again = pathlib.Path(out.parent) / "again.npz"
    subprocess.run(command[:-1] + [f"--out={again}"], check=True, capture_output=True, timeout=300)
    np.testing.assert_array_equal(demos.load(again).actions, data.actions)
    # An existing output is never replaced without --force.
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    self.assertEqual(result.returncode, 2)
    self.assertEqual(result.stderr.strip(), f"collect_demos.py: error: {out} exists; pass --force to replace it")


if __name__ == "__main__":
  absltest.main()
