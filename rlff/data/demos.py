"""Demonstration files: one self-describing .npz per set, validated on load.

Arrays (no pickles; loaded with allow_pickle=False):
  observations   [N, obs_dim] float32   flattened in the order of metadata.observation_layout
                 (or uint16 codes,      quantized: a wide set, e.g. Humanoid-v5's 348 columns, in
                 with observation_base  half the bytes, each column over its own range
                 [obs_dim] int64 and    (rlff/data/quantize.py); read as float32. float16 files
                 observation_step       of 2026-12-17 still load; none is written, since float16
                 [obs_dim] float64)     let D tell a set from a policy by its rounding)
  actions        [N, act_dim] float32
  rewards        [N] float32            dense reward of each step
  episode_starts [E] int64              index of each episode's first step (0, ..., < N)
  metadata       JSON string            domain, task, observation_layout, action_bounds,
                                        source (what made it, with parameters and seed),
                                        episode_returns, episode_seeds, format_version

Every problem found on load is a UserError naming the file and the mismatch, so a wrong file
stops a run before any training.
"""

import dataclasses
import io
import json
import pathlib
import zipfile

import numpy as np

from rlff.data import quantize
from rlff.errors import UserError
from rlff.files import atomic_write

FORMAT_VERSION = 1
ARRAYS = ("observations", "actions", "rewards", "episode_starts")
CODE_ARRAYS = ("observation_base", "observation_step")  # A quantized file's, beside ARRAYS.
REQUIRED_METADATA = ("format_version", "domain", "task", "observation_layout", "action_bounds",
                     "source", "episode_returns")
SHIPPED = pathlib.Path(__file__).resolve().parent / "demos"  # Sets rlff ships, one per task.


@dataclasses.dataclass
class Demonstrations:
  observations: np.ndarray
  actions: np.ndarray
  rewards: np.ndarray
  episode_starts: np.ndarray
  metadata: dict

  @property
  def num_episodes(self) -> int:
    return len(self.episode_starts)

  @property
  def task(self) -> str:
    return f"{self.metadata['domain']}-{self.metadata['task']}"

  def summary(self) -> str:
    returns = self.episode_returns()
    return (f"{self.task}, {self.num_episodes} episodes, {len(self.rewards)} steps, "
            f"dense return {returns.mean():.1f} ± {returns.std():.1f}")

  def episode_slices(self) -> list[slice]:
    ends = list(self.episode_starts[1:]) + [len(self.rewards)]
    return [slice(int(a), int(b)) for a, b in zip(self.episode_starts, ends)]

  def episode_returns(self) -> np.ndarray:
    return np.array([self.rewards[s].sum(dtype=np.float64) for s in self.episode_slices()])

  def select_episodes(self, keep: list[int]) -> "Demonstrations":
    """The episodes with the given indices, in order, with their metadata lists cut to match."""
    slices = self.episode_slices()
    parts = [slices[i] for i in keep]
    lengths = [s.stop - s.start for s in parts]
    starts = np.cumsum([0] + lengths[:-1]).astype(np.int64)
    take = lambda a: np.concatenate([a[s] for s in parts]) if parts else a[:0]
    metadata = dict(self.metadata)
    for key in ("episode_returns", "episode_seeds"):
      if key in metadata:
        metadata[key] = [metadata[key][i] for i in keep]
    return Demonstrations(take(self.observations), take(self.actions), take(self.rewards),
                          starts, metadata)


def environment_metadata(env, task: str) -> dict:
  """The fields that tie a file to an environment, from a rlff environment stack."""
  domain, name = task.split("-", 1)
  spec = env.action_spec()
  return {"domain": domain, "task": name, "observation_layout": [list(x) for x in env.layout],
          "action_bounds": {"minimum": np.broadcast_to(spec.minimum, spec.shape).tolist(),
                            "maximum": np.broadcast_to(spec.maximum, spec.shape).tolist()}}


def save(path, demos: Demonstrations, quantized: bool = False) -> pathlib.Path:
  """Writes atomically (temporary file, then rename): an existing file is never half-replaced.

  `quantized` stores the observations as 16-bit codes over each column's own range (rounding
  <= 1/131,068 of the range), which keeps a shipped set of a wide observation small;
  everything else stays float32."""
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  metadata = dict(demos.metadata, format_version=FORMAT_VERSION,
                  episode_returns=[float(r) for r in demos.episode_returns()])
  observations = {"observations": demos.observations.astype(np.float32)}
  if quantized:
    observations = dict(zip(("observations",) + CODE_ARRAYS,
                            quantize.encode(demos.observations)))
  buffer = io.BytesIO()
  np.savez_compressed(buffer, **observations, actions=demos.actions.astype(np.float32),
                      rewards=demos.rewards.astype(np.float32),
                      episode_starts=demos.episode_starts.astype(np.int64),
                      metadata=np.array(json.dumps(metadata, sort_keys=True)))
  atomic_write(path, buffer.getvalue())
  demos.metadata = metadata
  return path


def load(path, env=None, task: str | None = None) -> Demonstrations:
  """Reads and validates a file; with `env` and `task`, also checks it fits that environment."""
  path = pathlib.Path(path)

  def fail(message):
    raise UserError(f"{path}: {message}")

  arrays, metadata = _read(path, fail)
  demos = _checked(arrays, metadata, fail)
  if env is not None:
    check_environment(demos, env, task, fail)
  return demos


def from_arrays(name: str, arrays: dict, metadata: dict, env=None,
                task: str | None = None) -> Demonstrations:
  """A set made elsewhere (a Minari dataset, ...) from its arrays (ARRAYS) and metadata,
  validated as a file is; `name` is what a failure's one line names."""
  def fail(message):
    raise UserError(f"{name}: {message}")
  demos = _checked(arrays, dict(metadata, format_version=FORMAT_VERSION), fail)
  if env is not None:
    check_environment(demos, env, task, fail)
  return demos


def _read(path: pathlib.Path, fail) -> tuple[dict, dict]:
  """The arrays and the parsed metadata of an .npz file, or a one-line failure."""
  if not path.is_file():
    fail("no such file")
  with open(path, "rb") as f:  # numpy would call a text file "pickled (object) data".
    if f.read(4) != b"PK\x03\x04":
      fail("not an .npz file (it does not start as a zip archive does)")
  try:
    with np.load(path, allow_pickle=False) as data:
      missing = [k for k in ARRAYS + ("metadata",) if k not in data.files]
      if missing:
        fail(f"not a demonstration file: missing {', '.join(missing)}")
      arrays = {k: data[k] for k in ARRAYS + CODE_ARRAYS if k in data.files}
      metadata_text = data["metadata"]
  except UserError:
    raise
  except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as e:
    first = str(e).splitlines()[0] if str(e) else ""
    fail(f"unreadable or corrupt file ({type(e).__name__}: {first})")
  try:
    metadata = json.loads(str(metadata_text))
  except (json.JSONDecodeError, TypeError):
    fail("metadata is not valid JSON")
  if not isinstance(metadata, dict):
    fail("metadata is not a JSON object")
  missing = [k for k in REQUIRED_METADATA if k not in metadata]
  if missing:
    fail(f"metadata lacks {', '.join(missing)}")
  if metadata["format_version"] != FORMAT_VERSION:
    fail(f"format_version {metadata['format_version']!r}, this rlff reads {FORMAT_VERSION}")
  return arrays, metadata


def _checked(arrays: dict, metadata: dict, fail) -> Demonstrations:
  """The set, once its arrays agree with each other and with the metadata."""
  obs = _observations(arrays, fail)
  act, rew, starts = (arrays[k] for k in ARRAYS[1:])
  for name, array, dtype in (("observations", obs, np.float32), ("actions", act, np.float32),
                             ("rewards", rew, np.float32)):
    if array.dtype != dtype:
      fail(f"{name} have dtype {array.dtype}, expected {np.dtype(dtype)}")
  if obs.ndim != 2 or act.ndim != 2 or rew.ndim != 1 or starts.ndim != 1:
    fail(f"bad array ranks: observations {obs.shape}, actions {act.shape}, rewards {rew.shape}, "
         f"episode_starts {starts.shape}")
  n = obs.shape[0]
  if n == 0 or len(starts) == 0:
    fail("empty: no steps")
  if act.shape[0] != n or rew.shape[0] != n:
    fail(f"length mismatch: {n} observations, {act.shape[0]} actions, {rew.shape[0]} rewards")
  if not np.issubdtype(starts.dtype, np.integer):
    fail(f"episode_starts have dtype {starts.dtype}, expected integers")
  if starts[0] != 0 or np.any(np.diff(starts) <= 0) or starts[-1] >= n:
    fail(f"episode_starts must start at 0 and increase strictly below {n}")
  for name, array in (("observations", obs), ("actions", act), ("rewards", rew)):
    if not np.all(np.isfinite(array)):
      fail(f"{name} contain NaN or infinite values")
  demos = Demonstrations(obs, act, rew, starts.astype(np.int64), metadata)
  if len(metadata["episode_returns"]) != demos.num_episodes:
    fail(f"metadata has {len(metadata['episode_returns'])} episode returns for "
         f"{demos.num_episodes} episodes")
  layout_size = sum(size for _, size in metadata["observation_layout"])
  if layout_size != obs.shape[1]:
    fail(f"observation_layout sums to {layout_size}, observations have {obs.shape[1]} columns")
  return demos


def _observations(arrays: dict, fail) -> np.ndarray:
  """The observations as float32, decoded if the file stores them quantized."""
  obs = arrays["observations"]
  if obs.dtype == np.float16:
    return obs.astype(np.float32)
  if obs.dtype != np.uint16:
    return obs
  if any(k not in arrays for k in CODE_ARRAYS):
    fail(f"observations are 16-bit codes but {' or '.join(CODE_ARRAYS)} is missing")
  base, step = (arrays[k] for k in CODE_ARRAYS)
  if obs.ndim != 2 or base.shape != (obs.shape[1],) or step.shape != (obs.shape[1],):
    fail(f"observation codes {obs.shape} do not match base {base.shape} and step {step.shape}")
  return quantize.decode(obs, base, step)


def check_environment(demos: Demonstrations, env, task: str, fail) -> None:
  expected = environment_metadata(env, task)
  got = demos.task
  if got != task:
    fail(f"recorded on task {got}, not {task}")
  if [list(x) for x in demos.metadata["observation_layout"]] != expected["observation_layout"]:
    fail(f"observation layout {demos.metadata['observation_layout']} does not match "
         f"{task}'s {expected['observation_layout']}")
  act_dim = len(expected["action_bounds"]["minimum"])
  if demos.actions.shape[1] != act_dim:
    fail(f"actions have {demos.actions.shape[1]} dimensions, {task} has {act_dim}")
  if demos.metadata["action_bounds"] != expected["action_bounds"]:
    fail(f"action bounds {demos.metadata['action_bounds']} do not match {task}'s")


def shipped_path(task: str) -> pathlib.Path:
  return SHIPPED / f"{task}.npz"


def load_shipped(task: str, env) -> Demonstrations:
  path = shipped_path(task)
  if not path.exists():
    shipped = sorted(p.stem for p in SHIPPED.glob("*.npz"))
    raise UserError(f"no expert demonstrations ship for {task} (shipped: "
                    f"{', '.join(shipped) or 'none'}); make one with launch/collect_demos.py "
                    "and pass its path")
  return load(path, env, task)
