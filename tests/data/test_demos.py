"""Demonstration files: the format, its validation, and its errors."""

import json
import pathlib

import numpy as np
from absl.testing import absltest, parameterized

from rlff.data import demos
from rlff.envs import make_environment
from rlff.errors import UserError
from tests.helpers import small_set

ROOT = pathlib.Path(__file__).resolve().parents[2]
TASK = "cartpole-balance"


def write_npz(path, **arrays):
  np.savez(path, **arrays)
  return path



def _with_nan_at(observations: np.ndarray, index: int) -> np.ndarray:
  """`observations` with the element at flat `index` made NaN."""
  flat = np.arange(observations.size).reshape(observations.shape)
  return np.where(flat == index, np.nan, observations).astype(np.float32)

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

  def test_quantized_stores_codes_and_loads_float32_within_half_a_step(self):
    original = small_set()
    original.observations[:, 1] = 5.0 + 1e-4 * original.observations[:, 1]  # Offset, tiny spread.
    path = demos.save(self.dir / "codes.npz", original, quantized=True)
    with np.load(path, allow_pickle=False) as data:
      self.assertEqual((data["observations"].dtype, data["actions"].dtype),
                       (np.uint16, np.float32))
    loaded = demos.load(path, self.env, TASK)
    self.assertEqual(loaded.observations.dtype, np.float32)
    x = original.observations.astype(np.float64)
    bound = np.ptp(x, axis=0) / 131_068 + np.spacing(np.abs(original.observations)) / 2
    self.assertTrue(np.all(np.abs(loaded.observations - x) <= bound * (1 + 1e-9)))
    np.testing.assert_allclose(loaded.observations[:, 1].std(), original.observations[:, 1].std(),
                               rtol=1e-3)  # Float16 would have flattened this column.
    np.testing.assert_array_equal(loaded.actions, original.actions)

  def test_codes_without_their_scale_are_one_line(self):
    original = small_set()
    path = demos.save(self.dir / "codes.npz", original, quantized=True)
    with np.load(path, allow_pickle=False) as data:
      arrays = {k: data[k] for k in data.files if k != "observation_step"}
    write_npz(self.dir / "cut.npz", **arrays)
    with self.assertRaisesRegex(UserError, "observation_step is missing"):
      demos.load(self.dir / "cut.npz")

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
      ("nan", lambda a: {"observations": _with_nan_at(a["observations"], 7)},
       "observations contain NaN"),
      ("empty", lambda a: {key: a[key][:0] for key in
                           ("observations", "actions", "rewards", "episode_starts")},
       "empty: no steps"),
      ("length", lambda a: {"actions": a["actions"][:-1]},
       "length mismatch: 2000 observations, 1999 actions"),
      ("dtype", lambda a: {"actions": a["actions"].astype(np.float64)},
       "actions have dtype float64, expected float32"),
      ("starts", lambda a: {"episode_starts": np.array([0, 2500])},
       "episode_starts must start at 0 and increase strictly"),
      ("missing", lambda a: {"rewards": None}, "not a demonstration file: missing rewards"),
      ("returns", lambda a: {"metadata": {"episode_returns": [1.0]}},
       "metadata has 1 episode returns for 2 episodes"),
      ("version", lambda a: {"metadata": {"format_version": 9}}, "format_version 9"),
      ("layout", lambda a: {"metadata": {"observation_layout": [["position", 4]]}},
       "observation_layout sums to 4"),
  )
  def test_invalid_files(self, change, message):
    path = self.broken(**change(self.arrays()))
    with self.assertRaisesRegex(UserError, f"^{path}: {message}"):
      demos.load(path)

  def test_wrong_task(self):
    with self.assertRaisesRegex(UserError,
                                "recorded on task cartpole-balance, not cartpole-swingup"):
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
    garbage.write_bytes(b"PK\x03\x04" + b"\x00" * 100)
    with self.assertRaisesRegex(UserError, f"^{garbage}: unreadable or corrupt file"):
      demos.load(garbage)

  def test_a_file_that_is_not_an_npz_is_named_so(self):
    for name, content in (("text.npz", b"observations,actions\n1,2\n"),
                          ("zeros.npz", b"\x00" * 100)):
      path = self.dir / name
      path.write_bytes(content)
      with self.assertRaisesRegex(UserError, f"^{path}: not an .npz file"):
        demos.load(path)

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
    (self.dir / "garbage.npz").write_bytes(b"PK\x03\x04 not really a zip\n\nsecond line")
    for path in (self.dir / "absent.npz", self.dir / "garbage.npz"):
      with self.assertRaises(UserError, msg=str(path)) as raised:
        demos.load(path)
      self.assertNotIn("\n", str(raised.exception), str(path))


if __name__ == "__main__":
  absltest.main()
