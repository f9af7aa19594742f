"""Minari datasets (the Farama standard for demonstration data) as rlff's sets, and back.

`demos.path` and `failures.path` take `minari:<dataset id>`, read from Minari's local root
(`MINARI_DATASETS_PATH`, else `~/.minari/datasets`; nothing is downloaded: fetch a community set
with `minari download <id>` first). Its episodes become rlff's arrays — the observation each
action was taken in (Minari's episodes also hold the final one), the action, the reward — and
are validated against the task like any file: the dataset's environment, when it names one,
must be the task, and the observation size, action size and action bounds must be the task's.
The reward is taken as the task's dense reward, which is what Minari's MuJoCo sets record.

`export` writes an rlff set as a Minari dataset (an optional extra: pip install -e
'.[minari]'), with rlff's metadata as its description, so a round trip keeps what made it.
rlff's files keep no final observation, so an exported episode repeats its last one.
"""

import json

import numpy as np

from rlff.data.demos import Demonstrations, environment_metadata, from_arrays
from rlff.errors import UserError

PREFIX = "minari:"


def is_minari(path: str) -> bool:
  return str(path).startswith(PREFIX)


def _minari():
  try:
    import minari
  except ImportError:
    raise UserError("Minari datasets need Minari: pip install -e '.[minari]'") from None
  return minari


def _rlff_metadata(description) -> dict:
  """rlff's metadata where the dataset was exported by rlff (its description), else {}."""
  try:
    stored = json.loads(description or "")
  except (json.JSONDecodeError, TypeError):
    return {}
  return stored if isinstance(stored, dict) and "observation_layout" in stored else {}


def load(path: str, env, task: str) -> Demonstrations:
  """The Minari dataset `path` ("minari:<id>") as rlff's set, checked against `task`."""
  minari = _minari()
  dataset_id = path[len(PREFIX):]
  name = f"Minari dataset {dataset_id!r}"
  try:
    dataset = minari.load_dataset(dataset_id)
  except (FileNotFoundError, ValueError, KeyError, OSError) as e:
    raise UserError(f"{name}: not in the local Minari root ({str(e).splitlines()[0]})") from None
  stored = _rlff_metadata(dataset.storage.metadata.get("description"))
  recorded = dataset.env_spec.id if dataset.env_spec is not None else None
  if stored:
    recorded = f"{stored['domain']}-{stored['task']}"
  if recorded is not None and recorded != task:
    raise UserError(f"{name}: recorded on task {recorded}, not {task}")
  obs_space, act_space = dataset.observation_space, dataset.action_space
  want_obs, spec = env.observation_spec().shape, env.action_spec()
  if getattr(obs_space, "shape", None) != want_obs:
    raise UserError(f"{name}: observations of shape {getattr(obs_space, 'shape', obs_space)}, "
                    f"{task} has {want_obs}")
  if getattr(act_space, "shape", None) != spec.shape:
    raise UserError(f"{name}: actions of shape {getattr(act_space, 'shape', act_space)}, "
                    f"{task} has {spec.shape}")
  if not (np.allclose(act_space.low, spec.minimum) and np.allclose(act_space.high, spec.maximum)):
    raise UserError(f"{name}: action bounds [{act_space.low}, {act_space.high}] are not "
                    f"{task}'s")
  observations, actions, rewards, starts = [], [], [], []
  for episode in dataset.iterate_episodes():
    starts.append(sum(len(r) for r in rewards))
    observations.append(np.asarray(episode.observations)[:-1])
    actions.append(np.asarray(episode.actions))
    rewards.append(np.asarray(episode.rewards))
  if not rewards:
    raise UserError(f"{name}: empty: no episodes")
  arrays = {"observations": np.concatenate(observations).astype(np.float32),
            "actions": np.concatenate(actions).astype(np.float32),
            "rewards": np.concatenate(rewards).astype(np.float32),
            "episode_starts": np.array(starts, np.int64)}
  source = {"kind": "minari", "dataset_id": dataset_id,
            "algorithm_name": dataset.storage.metadata.get("algorithm_name")}
  if stored:
    source["exported_from"] = stored.get("source")
  metadata = dict(environment_metadata(env, task), source=source,
                  episode_returns=[float(r.sum(dtype=np.float64)) for r in rewards])
  return from_arrays(name, arrays, metadata, env, task)


def export(demos: Demonstrations, dataset_id: str, time_limit: int = 1000):
  """Writes `demos` to the local Minari root as `dataset_id`; an episode shorter than
  `time_limit` ends as a termination, one that reaches it as a truncation."""
  minari = _minari()
  import gymnasium
  from minari.data_collector import EpisodeBuffer
  bounds = demos.metadata["action_bounds"]
  buffers = []
  for i, part in enumerate(demos.episode_slices()):
    obs = demos.observations[part]
    length = len(obs)
    ended = np.zeros(length, bool)
    ended[-1] = True
    truncated = length >= time_limit
    buffers.append(EpisodeBuffer(
        id=i, observations=np.concatenate([obs, obs[-1:]]), actions=demos.actions[part],
        rewards=demos.rewards[part].astype(np.float64),
        terminations=ended & (not truncated), truncations=ended & truncated))
  observation_space = gymnasium.spaces.Box(-np.inf, np.inf, demos.observations.shape[1:],
                                           np.float32)
  action_space = gymnasium.spaces.Box(np.array(bounds["minimum"], np.float32),
                                      np.array(bounds["maximum"], np.float32), dtype=np.float32)
  source = demos.metadata.get("source", {})
  return minari.create_dataset_from_buffers(
      dataset_id, buffers, observation_space=observation_space, action_space=action_space,
      algorithm_name=str(source.get("learner", source.get("kind", "rlff"))),
      description=json.dumps(demos.metadata, sort_keys=True), author="rlff")
