"""Stepping figures of one task, each a rate of random-action control steps per second:

  raw_mj_step    the physics alone: the control step's substeps of plain `mujoco.mj_step` with a
                 control write, no task code, one process (the limit every figure is a ratio of:
                 `ratio_to_raw_mj_step`);
  env_step       bare dm_control env.step, one process (the baseline; a Gymnasium task's own
                 env.step for those);
  env_step_allcores  the same in one process per core at once (their sum): what the cores
                 deliver together, the ceiling for any runtime on this machine;
  rlff_env_step  rlff's environment (dm_control with memoized named indexing, flattening,
                 the sparse wrapper), one process;
  batch          rlff's environment batch (rlff.envs.make_batch: the batched physics path where
                 the task has a port) of one actor's environments, one process;
  batch_allcores the same in one process per core at once (their sum).
"""

import concurrent.futures
import multiprocessing
import os
import time

import numpy as np

from benchmarks.report import emit

NAMES = ("raw_mj_step", "env_step", "env_step_allcores", "rlff_env_step", "batch",
         "batch_allcores")


def reference_env(task: str):
  """The task's own environment: dm_control's, or Gymnasium's inside rlff's adapter."""
  from rlff.envs import is_gymnasium
  if is_gymnasium(task):
    from rlff.envs.gymnasium_tasks import GymnasiumEnvironment
    return GymnasiumEnvironment(task, seed=0)
  from rlff.envs.suite import load_dm_control
  return load_dm_control(task, seed=0)


def _episode_lengths(env, actions, steps: int = 3000) -> list[int]:
  """Lengths of the random-action episodes of `env` (its own step), for the raw loop to restart
  where the task's episodes end without running the task's termination check."""
  lengths, length = [], 0
  env.reset()
  for t in range(steps):
    length += 1
    if env.step(actions[t % len(actions)]).last():
      lengths.append(length)
      length = 0
      env.reset()
  return lengths or [steps]


def raw_mj_step(task: str, seconds: float) -> float:
  """Control steps/s of the physics alone: a control write and the step's substeps of
  `mujoco.mj_step`, no observation, reward or termination check. Episodes restart after the
  lengths the task's own random-action episodes had (its time limit; a Gymnasium task's falls),
  so the physics runs on the kind of states the environments run on (a fallen robot's contacts
  cost more) and pays the same resets."""
  import mujoco

  from rlff.envs import is_gymnasium, private
  env = reference_env(task)
  spec = env.action_spec()
  actions = np.random.default_rng(0).uniform(spec.minimum, spec.maximum, (1000, *spec.shape))
  lengths = _episode_lengths(env, actions)
  env.reset()
  if is_gymnasium(task):
    inner = env.env.unwrapped
    model, data, substeps = inner.model, inner.data, inner.frame_skip
  else:
    model, data, substeps = env.physics.model.ptr, env.physics.data.ptr, private.substeps(env)
  steps, episode, start = 0, 0, time.perf_counter()
  while time.perf_counter() - start < seconds:
    for t in range(lengths[episode % len(lengths)]):
      data.ctrl[:] = actions[t % len(actions)]
      mujoco.mj_step(model, data, substeps)
    steps += lengths[episode % len(lengths)]
    episode += 1
    env.reset()
  return steps / (time.perf_counter() - start)


def batch(task: str, seconds: float, num_envs: int) -> float:
  """Steps/s of rlff's environment batch, one process."""
  from rlff.envs import make_batch
  envs = make_batch(task, list(range(num_envs)))
  envs.reset()
  spec = envs.action_spec()
  actions = np.random.default_rng(0).uniform(spec.minimum, spec.maximum,
                                             (50, num_envs, *spec.shape)).astype(np.float32)
  steps, start = 0, time.perf_counter()
  while time.perf_counter() - start < seconds:
    for action in actions:
      envs.step(action)
    steps += actions.shape[0] * num_envs
  return steps / (time.perf_counter() - start)


def env_step(task: str, seconds: float, rlff_env: bool = False) -> float:
  """Steps/s of the task's own environment, or of rlff's stack around it."""
  if rlff_env:
    from rlff.envs import make_environment
    env = make_environment(task, seed=0)
  else:
    env = reference_env(task)
  spec = env.action_spec()
  rng = np.random.default_rng(0)
  env.reset()
  steps, start = 0, time.perf_counter()
  while time.perf_counter() - start < seconds:
    if env.step(rng.uniform(spec.minimum, spec.maximum)).last():
      env.reset()
    steps += 1
  return steps / (time.perf_counter() - start)


class AllCores:
  """One process per core, started once for every all-cores figure of a bench run: with several
  tasks, spawning them (and importing torch and the simulators) per figure was most of the run.
  A context manager, so the processes end with the run."""

  def __init__(self):
    self.cores = os.cpu_count() or 1
    self._pool = None

  def __enter__(self) -> "AllCores":
    return self

  def __exit__(self, *exc) -> None:
    if self._pool is not None:
      self._pool.shutdown()

  def rate(self, function, *args) -> float:
    """Sum of `function(*args)`'s rates in every process, all running at the same time."""
    if self._pool is None:
      self._pool = concurrent.futures.ProcessPoolExecutor(
          self.cores, mp_context=multiprocessing.get_context("spawn"))
    warm = (args[0], 0.2, *args[2:])
    list(self._pool.map(function, *[[a] * self.cores for a in warm]))  # Environments built once.
    return sum(self._pool.map(function, *[[a] * self.cores for a in args]))


def stepping(task: str, seconds: float, repeats: int, num_envs: int, pool: AllCores) -> dict:
  """Medians over alternating repeats of every stepping figure of one task."""
  figures = {name: [] for name in NAMES}
  for _ in range(repeats):
    figures["raw_mj_step"].append(raw_mj_step(task, seconds))
    figures["env_step"].append(env_step(task, seconds))
    figures["env_step_allcores"].append(pool.rate(env_step, task, seconds))
    figures["rlff_env_step"].append(env_step(task, seconds, True))
    figures["batch"].append(batch(task, seconds, num_envs))
    figures["batch_allcores"].append(pool.rate(batch, task, seconds, num_envs))
  return {name: float(np.median(values)) for name, values in figures.items()}


def emit_stepping(task: str, figures: dict, num_envs: int, steal) -> None:
  raw, bare = figures["raw_mj_step"], figures["env_step"]
  for name, sps in figures.items():
    cores = os.cpu_count() if name.endswith("allcores") else 1
    extra = {"envs": num_envs} if name.startswith("batch") else {}
    emit(name=name, task=task, processes=cores, sps=round(sps, 1), **extra,
         ratio_to_raw_mj_step=round(sps / (raw * cores), 3),
         ratio_to_env_step=round(sps / bare, 3),
         **({"cpu_steal": steal} if name == "raw_mj_step" else {}))
