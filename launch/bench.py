"""Throughput figures for one task, one JSON object per line (compare ratios from one run).

  python launch/bench.py --task=walker-walk
  python launch/bench.py --env_only --task=walker-walk,cheetah-run,Hopper-v5   # stepping only

  raw_mj_step    the physics alone: the control step's substeps of plain `mujoco.mj_step` with a
                 control write, no task code, one process (the limit every figure is a ratio of:
                 `ratio_to_raw_mj_step`);
  env_step       bare dm_control env.step with random actions, one process (the baseline; a
                 Gymnasium task's own env.step for those);
  env_step_allcores  the same in one process per core at once (their sum): what the cores
                 deliver together, the ceiling for any runtime on this machine;
  rlff_env_step  rlff's environment (dm_control with memoized named indexing, flattening,
                 the sparse wrapper) with random actions, one process;
  batch          rlff's environment batch (rlff.envs.make_batch: the batched physics path where
                 the task has a port) of one actor's environments, random actions, one process;
  batch_allcores the same in one process per core at once (their sum);
  actor_1proc    one Actor (policy inference included) in this process;
  actor_allcores the process runtime's actors on every core (collection only);
  train          end-to-end training steps/s with the default config (collect + update;
                 periodic evaluation and checkpoints off);
  train_against  with --train_against=key=value (repeatable): the same training with those
                 settings (e.g. earlier defaults), run after `train` in the same process, and
                 `learner_ratio`, train's learner seconds per iteration over these;
  ray            with --ray: the Ray runtime's collection against the process runtime's, same
                 actors and environments, and the time per iteration it adds;
  peer_envpool   with --peers: EnvPool's batch of the task (its C++ port), one actor's number
                 of environments on one thread, random actions, with `ratio_to_raw_mj_step`
                 and `ratio_to_batch` (rlff's batch over EnvPool's: < 1 where EnvPool is faster);
  peer_sb3_train with --peers: Stable-Baselines3 PPO end to end at rlff's PPO settings, one
                 environment process per core, --peer_train_steps steps, `ratio_to_env_step`.
                 Neither library is a dependency: where one is not installed, the figure has
                 `skipped` and the reason instead (launch/bench_peers.py);
  update_step    with --update_only (and nothing else): the PPO update alone on a synthetic
                 batch, one thread, milliseconds per minibatch step for minibatches from 128
                 samples to the whole batch; then `update_cost`, a line fitted through the
                 sizes up to the config's minibatch (fixed ms a step + ms per 1000 samples),
                 the share of the config's step that is arithmetic (the ratio an update with
                 no per-op overhead at all would reach) and `half_minibatch_ratio`, a step on
                 half the samples over a full one (what splitting each minibatch over two
                 cores would reach if they cost nothing to keep in step);
  update_option  with --update_options (and nothing else): the whole update (the config's
                 epochs and minibatches, one thread unless said) as training runs it
                 (`as_trained`: fused Adam), with Adam's `foreach` form, on two threads, with
                 `torch.compile` of the minibatch loss (its backward compiled with it),
                 compiled on two threads, and the whole minibatch step compiled
                 (`compiled_step`, runtime.compiled_update); then one and two threads at
                 half and twice the minibatch, alternating (at least 7 of each), and
                 `speedup`, the seconds of `against` (as_trained, or one thread at the same
                 rows) over the option's;
  update_against with --update_only and --train_against: the whole update (the config's
                 epochs and minibatches, on its runtime.learner_threads) with the default
                 settings and with those, alternating
                 (at least 5 of each), and
                 `update_ratio`, the first's seconds over the second's;
  train_policy_lag  with --overlap: the same training with runtime.policy_lag=1 (the actors
                 collect the next rollout during the update), and its `learner_ratio`.

`cpu_steal` (on env_step: over all the collection figures; on train: over training) is the
share of CPU time the hypervisor gave to other guests. On a shared host, figures measured while
it is well above 0 are not comparable with quiet ones.
"""

import _bootstrap  # noqa: F401  pylint: disable=unused-import

import functools
import json
import os
import time
import typing

import numpy as np
from absl import flags

from configs.base import get_base_config
from rlff.errors import UserError
from rlff.experiments import cli
from rlff.experiments.config import resolve, validate

_TASK = flags.DEFINE_list("task", ["walker-walk"], "Tasks (suite `domain-task` or Gymnasium "
                          "ids); all but --env_only figures use the first.")
_ENV_ONLY = flags.DEFINE_bool("env_only", False, "Only the stepping figures (raw_mj_step, "
                              "env_step, rlff_env_step, batch, batch_allcores), for each task.")
_METHOD = flags.DEFINE_string("method", "ppo", "Method for `train` (ppo: the PPO core alone; the "
                              "discriminator methods need the task's shipped demonstrations).")
_SECONDS = flags.DEFINE_float("seconds", 5.0, "Approximate duration of each measurement.")
_TRAIN_STEPS = flags.DEFINE_integer("train_steps", 200_000, "Environment steps for `train`.")
_LEARNER_THREADS = flags.DEFINE_integer("learner_threads", None,
                                        "runtime.learner_threads for `train` (default: config's).")
_RAY = flags.DEFINE_bool("ray", False, "Also compare the Ray runtime with the process runtime.")
_ONLY_RAY = flags.DEFINE_bool("only_ray", False, "Only the Ray comparison.")
_OVERLAP = flags.DEFINE_bool("overlap", False, "Also train with collection overlapping the "
                             "update (`train_policy_lag`: runtime.policy_lag=1).")
LAG = {"runtime.policy_lag": 1}
_TRAIN_AGAINST = flags.DEFINE_multi_string(
    "train_against", [], "key=value config setting (repeatable) for a second `train` figure "
    "in the same run, e.g. --train_against=ppo.epochs=10 --train_against=ppo.learning_rate=1e-3.")
_SET = flags.DEFINE_multi_string(
    "set", [], "key=value config setting (repeatable) for every configuration this run "
    "measures, e.g. --set=runtime.compiled_update=false to time the eager update's layout.")
_PEERS = flags.DEFINE_bool("peers", False, "Also time EnvPool and Stable-Baselines3 where they "
                           "are installed (`peer_envpool`, `peer_sb3_train`).")
_PEER_TRAIN_STEPS = flags.DEFINE_integer("peer_train_steps", 20_480,
                                         "Environment steps for `peer_sb3_train`.")
_UPDATE_ONLY = flags.DEFINE_bool("update_only", False, "Only the PPO update's cost by minibatch "
                                 "size (`update_step`, `update_cost`).")
_UPDATE_OPTIONS = flags.DEFINE_bool(
    "update_options", False, "Only the whole PPO update under each speed option torch offers "
    "publicly, alternating (`update_option`; needs a C++ compiler for torch.compile).")
_REPEATS = flags.DEFINE_integer("repeats", 3, "Alternating repeats of the collection figures; "
                                "the median of each is reported.")


def _emit(**record):
  print(json.dumps(record), flush=True)


def _cpu_times():
  """The machine's CPU time counters (Linux /proc/stat), or None where there are none."""
  try:
    with open("/proc/stat") as f:
      return [int(x) for x in f.readline().split()[1:]]
  except (OSError, ValueError):
    return None


def _steal_since(before):
  """Share of CPU time the hypervisor gave to other guests since a _cpu_times() reading (the
  8th counter): on a shared host, the figure that says a measurement was starved."""
  after = _cpu_times()
  if before is None or after is None or len(before) < 8:
    return None
  total = sum(after) - sum(before)
  return round((after[7] - before[7]) / total, 4) if total > 0 else None


def _reference_env(task: str):
  """The task's own environment: dm_control's, or Gymnasium's inside rlff's adapter."""
  from rlff.envs import is_gymnasium  # pylint: disable=g-import-not-at-top
  if is_gymnasium(task):
    from rlff.envs.gymnasium_tasks import GymnasiumEnvironment  # pylint: disable=g-import-not-at-top
    return GymnasiumEnvironment(task, seed=0)
  from rlff.envs.suite import load_dm_control  # pylint: disable=g-import-not-at-top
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


def bench_raw_mj_step(task: str, seconds: float) -> float:
  """Control steps/s of the physics alone: a control write and the step's substeps of
  `mujoco.mj_step`, no observation, reward or termination check. Episodes restart after the
  lengths the task's own random-action episodes had (its time limit; a Gymnasium task's falls),
  so the physics runs on the kind of states the environments run on (a fallen robot's contacts
  cost more) and pays the same resets."""
  import mujoco  # pylint: disable=g-import-not-at-top
  from rlff.envs import is_gymnasium  # pylint: disable=g-import-not-at-top
  env = _reference_env(task)
  spec = env.action_spec()
  actions = np.random.default_rng(0).uniform(spec.minimum, spec.maximum, (1000, *spec.shape))
  lengths = _episode_lengths(env, actions)
  env.reset()
  if is_gymnasium(task):
    inner = env.env.unwrapped
    model, data, substeps = inner.model, inner.data, inner.frame_skip
  else:
    from rlff.envs import private  # pylint: disable=g-import-not-at-top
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


def bench_batch(task: str, seconds: float, num_envs: int) -> float:
  """Random-action environment steps/s of rlff's environment batch, one process."""
  from rlff.envs import make_batch  # pylint: disable=g-import-not-at-top
  batch = make_batch(task, list(range(num_envs)))
  batch.reset()
  spec = batch.action_spec()
  actions = np.random.default_rng(0).uniform(spec.minimum, spec.maximum,
                                             (50, num_envs, *spec.shape)).astype(np.float32)
  steps, start = 0, time.perf_counter()
  while time.perf_counter() - start < seconds:
    for action in actions:
      batch.step(action)
    steps += actions.shape[0] * num_envs
  return steps / (time.perf_counter() - start)


_POOL = []  # One process per core, started once for every all-cores figure of the run.


def _allcores(function, *args) -> float:
  """Sum of `function(*args)`'s rates in one process per core, all running at the same time.
  The processes are spawned (and import torch and the simulators) once per bench run, not once
  per figure: with several tasks that start-up was most of the run."""
  import concurrent.futures  # pylint: disable=g-import-not-at-top
  import multiprocessing  # pylint: disable=g-import-not-at-top
  cores = os.cpu_count() or 1
  if not _POOL:
    _POOL.append(concurrent.futures.ProcessPoolExecutor(
        cores, mp_context=multiprocessing.get_context("spawn")))
  pool = _POOL[0]
  warm = (args[0], 0.2, *args[2:])
  list(pool.map(function, *[[a] * cores for a in warm]))  # This task's environments, built once.
  return sum(pool.map(function, *[[a] * cores for a in args]))


def bench_env_step(task: str, seconds: float, rlff_env: bool = False) -> float:
  """Random-action steps/s of the task's own environment, or of rlff's stack around it."""
  if rlff_env:
    from rlff.envs import make_environment  # pylint: disable=g-import-not-at-top
    env = make_environment(task, seed=0)
  else:
    env = _reference_env(task)
  spec = env.action_spec()
  rng = np.random.default_rng(0)
  env.reset()
  steps, start = 0, time.perf_counter()
  while time.perf_counter() - start < seconds:
    if env.step(rng.uniform(spec.minimum, spec.maximum)).last():
      env.reset()
    steps += 1
  return steps / (time.perf_counter() - start)


def bench_ray(config, seconds: float, repeats: int) -> None:
  from rlff.runtime import ray_runtime  # pylint: disable=g-import-not-at-top
  ray = ray_runtime.import_ray()
  ray_runtime.connect(num_cpus=config.runtime.num_actors)
  try:
    local, remote = [], []
    for _ in range(repeats):
      local.append(bench_actors(config, seconds, "processes"))
      remote.append(bench_actors(config, seconds, "ray"))
  finally:
    ray.shutdown()
  local, remote = np.median(local), np.median(remote)
  batch = config.ppo.num_envs * config.ppo.unroll_length
  _emit(name="ray", task=config.task, actors=config.runtime.num_actors, envs=config.ppo.num_envs,
        processes_sps=round(local, 1), ray_sps=round(remote, 1),
        ratio_to_processes=round(remote / local, 3),
        added_seconds_per_iteration=round(batch / remote - batch / local, 4), batch=batch)


def _update_rig(config):
  """(learner, synthetic batch): the agent, optimizer and update built as the learner builds
  them, random data (the update's cost does not depend on the values)."""
  import torch  # pylint: disable=g-import-not-at-top
  from rlff.experiments.build import env_specs, make_agent, make_learner  # pylint: disable=g-import-not-at-top
  from rlff.experiments.config import resolve  # pylint: disable=g-import-not-at-top
  config = resolve(config)
  obs_dim, act_dim = env_specs(config.task)
  learner = make_learner(config, make_agent(config, obs_dim, act_dim), obs_dim, act_dim, 1000)
  n = config.ppo.num_envs * config.ppo.unroll_length
  generator = torch.Generator().manual_seed(0)
  batch = {"observation": torch.randn(n, obs_dim, generator=generator),
           "action": torch.randn(n, act_dim, generator=generator),
           "log_prob": torch.randn(n, generator=generator) - act_dim,
           "advantage": torch.randn(n, generator=generator),
           "return": torch.randn(n, generator=generator)}
  return learner, batch


def _update_seconds(learner, batch, epochs: int, num_minibatches: int) -> float:
  """Seconds of one call of the learner's update."""
  import torch  # pylint: disable=g-import-not-at-top
  c = learner.config
  start = time.perf_counter()
  learner.ppo_update(learner.agent, learner.optimizer, batch, epochs=epochs,
                     num_minibatches=num_minibatches, clip_eps=c.clip_eps,
                     value_coef=c.value_coef, entropy_coef=c.entropy_coef,
                     max_grad_norm=c.max_grad_norm, generator=torch.Generator().manual_seed(0),
                     step=learner.minibatch_step)
  return time.perf_counter() - start


def bench_update(config, repeats: int, min_steps: int = 40) -> dict[int, float]:
  """Seconds per minibatch step of the config's update by minibatch size."""
  learner, batch = _update_rig(config)
  n = batch["return"].shape[0]
  counts = [k for k in (2**i for i in range(12)) if n % k == 0 and n // k >= 128]

  def per_step(k: int) -> float:
    epochs = max(1, min_steps // k)
    return _update_seconds(learner, batch, epochs, k) / (epochs * k)

  for k in counts:  # Warm-up: allocator, first calls.
    per_step(k)
  times = {k: [] for k in counts}
  for _ in range(repeats):  # Alternating, so drift on a shared host hits every size alike.
    for k in counts:
      times[k].append(per_step(k))
  return {n // k: float(np.median(v)) for k, v in times.items()}


def bench_update_against(configs: list, repeats: int) -> list[float]:
  """Seconds of each config's whole update (its epochs and minibatches), the configs
  alternating, after one warm-up call each."""
  import torch  # pylint: disable=g-import-not-at-top
  rigs = [_update_rig(config) for config in configs]
  threads = [resolve(config).runtime.learner_threads for config in configs]

  def seconds_of(rig, num_threads):
    learner, batch = rig
    torch.set_num_threads(num_threads)  # Each config's own, as training sets it.
    try:
      return _update_seconds(learner, batch, learner.config.epochs, learner.config.num_minibatches)
    finally:
      torch.set_num_threads(1)

  for rig, num_threads in zip(rigs, threads):  # Warm-up.
    seconds_of(rig, num_threads)
  times = [[] for _ in rigs]
  for _ in range(repeats):
    for rig, num_threads, seconds in zip(rigs, threads, times):
      seconds.append(seconds_of(rig, num_threads))
  return [float(np.median(seconds)) for seconds in times]


class _Option(typing.NamedTuple):
  """One way of running the update in bench_update_options."""
  minibatches: int
  threads: int = 1
  foreach_adam: bool = False   # Adam's `foreach` form instead of the fused one training uses.
  compiled_loss: bool = False  # torch.compile of the minibatch loss alone.
  compiled_step: bool = False  # The whole minibatch step compiled (runtime.compiled_update).


def bench_update_options(config, repeats: int) -> dict[str, float]:
  """Seconds of the config's whole update under each public torch option, alternating:
  as training runs it (fused Adam, one thread), Adam's `foreach` form, two threads,
  `torch.compile` of the minibatch loss (its backward compiled with it), and both, the whole
  minibatch step compiled (runtime.compiled_update); then one and two threads at half and twice
  the config's minibatch (`<threads>_threads_<rows>_rows`, the measurement behind
  runtime.layout's rows-per-thread rule)."""
  import contextlib  # pylint: disable=g-import-not-at-top
  from unittest import mock  # pylint: disable=g-import-not-at-top
  import torch  # pylint: disable=g-import-not-at-top
  from rlff.agent import compiled_step, ppo  # pylint: disable=g-import-not-at-top
  compiled = torch.compile(ppo.minibatch_loss, dynamic=False)
  k = config.ppo.num_minibatches
  batch_size = config.ppo.num_envs * config.ppo.unroll_length
  options = {"as_trained": _Option(minibatches=k),
             "foreach_adam": _Option(minibatches=k, foreach_adam=True),
             "two_threads": _Option(minibatches=k, threads=2),
             "compiled": _Option(minibatches=k, compiled_loss=True),
             "compiled_two_threads": _Option(minibatches=k, threads=2, compiled_loss=True),
             "compiled_step": _Option(minibatches=k, compiled_step=True)}
  for minibatches in (2 * k, k // 2):
    if minibatches >= 1 and batch_size % minibatches == 0:
      for threads in (1, 2):
        options[f"{threads}_threads_{batch_size // minibatches}_rows"] = _Option(
            minibatches=minibatches, threads=threads)
  rigs = {}
  for name, option in options.items():
    learner, batch = _update_rig(config)
    if option.foreach_adam:
      learner.optimizer = torch.optim.Adam(learner.agent.parameters(),
                                           lr=config.ppo.learning_rate, eps=1e-5, foreach=True)
    learner.minibatch_step = (compiled_step.CompiledStep() if option.compiled_step
                              else ppo.autograd_step)
    rigs[name] = learner, batch

  def seconds_of(name):
    option = options[name]
    learner, batch = rigs[name]
    torch.set_num_threads(option.threads)
    patch = mock.patch.object(ppo, "minibatch_loss", compiled) if option.compiled_loss else (
        contextlib.nullcontext())
    try:
      with patch:
        return _update_seconds(learner, batch, config.ppo.epochs, option.minibatches)
    finally:
      torch.set_num_threads(1)

  for name in options:  # Warm-up (and compilation).
    seconds_of(name)
    seconds_of(name)
  times = {name: [] for name in options}
  for _ in range(repeats):
    for name in options:
      times[name].append(seconds_of(name))
  return {name: float(np.median(t)) for name, t in times.items()}


def emit_update(config, step_seconds: dict[int, float]) -> None:
  size = config.ppo.num_envs * config.ppo.unroll_length // config.ppo.num_minibatches
  for samples, seconds in sorted(step_seconds.items()):
    _emit(name="update_step", task=config.task, minibatch=samples,
          ms_per_step=round(seconds * 1e3, 3))
  fitted = sorted(s for s in step_seconds if s <= size)
  slope, fixed = np.polyfit(fitted, [step_seconds[s] * 1e3 for s in fitted], 1)
  full = step_seconds[size] * 1e3
  extra = {}
  if size // 2 in step_seconds:
    extra["half_minibatch_ratio"] = round(step_seconds[size // 2] * 1e3 / full, 3)
  _emit(name="update_cost", task=config.task, minibatch=size, ms_per_step=round(full, 3),
        fixed_ms=round(fixed, 3), ms_per_1000_samples=round(slope * 1e3, 3),
        arithmetic_share=round(slope * size / full, 3), fitted_sizes=fitted,
        update_seconds=round(full * config.ppo.epochs * config.ppo.num_minibatches / 1e3, 4),
        **extra)


def bench_stepping(task: str, seconds: float, repeats: int, num_envs: int) -> dict:
  """Medians over alternating repeats of every stepping figure of one task."""
  figures = {"raw_mj_step": [], "env_step": [], "env_step_allcores": [], "rlff_env_step": [],
             "batch": [], "batch_allcores": []}
  for _ in range(repeats):
    figures["raw_mj_step"].append(bench_raw_mj_step(task, seconds))
    figures["env_step"].append(bench_env_step(task, seconds))
    figures["env_step_allcores"].append(_allcores(bench_env_step, task, seconds))
    figures["rlff_env_step"].append(bench_env_step(task, seconds, True))
    figures["batch"].append(bench_batch(task, seconds, num_envs))
    figures["batch_allcores"].append(_allcores(bench_batch, task, seconds, num_envs))
  return {name: float(np.median(values)) for name, values in figures.items()}


def emit_peer_envpool(task: str, figures: dict, num_envs: int) -> None:
  import bench_peers  # pylint: disable=g-import-not-at-top
  sps = bench_peers.envpool_steps_per_second(task, _SECONDS.value, num_envs)
  if isinstance(sps, str):
    _emit(name="peer_envpool", task=task, skipped=sps)
    return
  _emit(name="peer_envpool", task=task, envpool_id=bench_peers.envpool_id(task), envs=num_envs,
        threads=1, sps=round(sps, 1), ratio_to_raw_mj_step=round(sps / figures["raw_mj_step"], 3),
        ratio_to_batch=round(figures["batch"] / sps, 3))


def emit_peer_sb3(config, bare: float) -> None:
  import bench_peers  # pylint: disable=g-import-not-at-top
  sps = bench_peers.sb3_train_steps_per_second(config.task, _PEER_TRAIN_STEPS.value, config.ppo)
  if isinstance(sps, str):
    _emit(name="peer_sb3_train", task=config.task, skipped=sps)
    return
  _emit(name="peer_sb3_train", task=config.task, envs=os.cpu_count(),
        steps=_PEER_TRAIN_STEPS.value, sps=round(sps, 1), ratio_to_env_step=round(sps / bare, 3))


def emit_stepping(task: str, figures: dict, num_envs: int, steal) -> None:
  raw, bare = figures["raw_mj_step"], figures["env_step"]
  for name, sps in figures.items():
    cores = os.cpu_count() if name.endswith("allcores") else 1
    extra = {"envs": num_envs} if name.startswith("batch") else {}
    _emit(name=name, task=task, processes=cores, sps=round(sps, 1), **extra,
          ratio_to_raw_mj_step=round(sps / (raw * cores), 3),
          ratio_to_env_step=round(sps / bare, 3),
          **({"cpu_steal": steal} if name == "raw_mj_step" else {}))


def bench_actors(config, seconds: float, kind: str) -> float:
  from rlff.experiments.build import actor_layout, env_specs, make_agent  # pylint: disable=g-import-not-at-top
  from rlff.runtime import make_runtime  # pylint: disable=g-import-not-at-top
  obs_dim, act_dim = env_specs(config.task)
  variables = make_agent(config, obs_dim, act_dim).policy_variables()
  with make_runtime(kind, actor_layout(config, obs_dim, act_dim)) as runtime:
    runtime.collect(variables)  # Warm-up: process start, first episode resets.
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
      steps += runtime.collect(variables).num_steps
    return steps / (time.perf_counter() - start)


def bench_train(config, run_dir) -> dict:
  """Steady-state rate: the median over iterations of perf/sps (collect + update), leaving out
  the last iteration (it evaluates) and the first (worker start-up)."""
  import csv  # pylint: disable=g-import-not-at-top
  import pathlib  # pylint: disable=g-import-not-at-top
  from rlff.experiments.train import train  # pylint: disable=g-import-not-at-top
  train(config, run_dir, tensorboard=False)
  with open(pathlib.Path(run_dir) / "metrics.csv", newline="") as f:
    rows = list(csv.DictReader(f))
  sps = float(np.median([float(row["perf/sps"]) for row in rows[1:-1]]))
  return {"sps": sps, "steps": int(rows[-1]["step"]),
          "learner_seconds": float(np.median([float(r["perf/learner_seconds"]) for r in rows[1:-1]]))}


def main(argv):
  del argv
  import torch  # pylint: disable=g-import-not-at-top
  base = get_base_config()
  base.task = _TASK.value[0]
  _apply(base, _set_settings(), "--set")
  base = resolve(base)  # The layout training's default picks on this machine.
  torch.set_num_threads(1)
  # numpy's BLAS on one thread too, as training sets it (runtime.learner_threads): its idle
  # threads spin on the other core, where an actor runs.
  import threadpoolctl  # pylint: disable=g-import-not-at-top
  threadpoolctl.threadpool_limits(1, user_api="blas")
  one = get_base_config()
  _apply(one, _set_settings(), "--set")
  one.task, one.runtime.num_actors = base.task, 1
  one.ppo.num_envs = base.ppo.num_envs // base.runtime.num_actors
  one = resolve(one)
  train_config = _train_config(base.task, {})
  against = _settings(_TRAIN_AGAINST.value)  # Built (and checked) before anything is measured.
  against_config = _train_config(base.task, against) if against else None
  if _RAY.value or _ONLY_RAY.value:
    bench_ray(base, _SECONDS.value, _REPEATS.value)
    if _ONLY_RAY.value:
      return
  if _UPDATE_OPTIONS.value:
    seconds = bench_update_options(train_config, max(7, _REPEATS.value))
    for name, value in seconds.items():
      against = name.replace("2_threads", "1_threads") if name.endswith("_rows") else "as_trained"
      _emit(name="update_option", task=base.task, option=name, update_seconds=round(value, 5),
            speedup=round(seconds[against] / value, 3), against=against)
    return
  if _UPDATE_ONLY.value:
    emit_update(train_config, bench_update(train_config, _REPEATS.value))
    if against_config is not None:
      update, update_against = bench_update_against([train_config, against_config],
                                                    max(5, _REPEATS.value))
      _emit(name="update_against", task=base.task, update_seconds=round(update, 5),
            against_update_seconds=round(update_against, 5),
            update_ratio=round(update / update_against, 3), settings=against)
    return
  per_actor = base.ppo.num_envs // base.runtime.num_actors
  if _ENV_ONLY.value:
    for task in _TASK.value:
      before = _cpu_times()
      figures = bench_stepping(task, _SECONDS.value, _REPEATS.value, per_actor)
      emit_stepping(task, figures, per_actor, _steal_since(before))
      if _PEERS.value:
        emit_peer_envpool(task, figures, per_actor)
    return
  before = _cpu_times()
  figures = bench_stepping(base.task, _SECONDS.value, _REPEATS.value, per_actor)
  single, every = [], []
  for _ in range(_REPEATS.value):
    single.append(bench_actors(one, _SECONDS.value, "inprocess"))
    every.append(bench_actors(base, _SECONDS.value, "processes"))
  emit_stepping(base.task, figures, per_actor, _steal_since(before))
  if _PEERS.value:
    emit_peer_envpool(base.task, figures, per_actor)
  bare, raw = figures["env_step"], figures["raw_mj_step"]
  single, every = np.median(single), np.median(every)
  _emit(name="actor_1proc", task=base.task, envs=one.ppo.num_envs, sps=round(single, 1),
        ratio_to_env_step=round(single / bare, 3), ratio_to_raw_mj_step=round(single / raw, 3))
  _emit(name="actor_allcores", task=base.task, actors=base.runtime.num_actors,
        envs=base.ppo.num_envs, sps=round(every, 1), ratio_to_env_step=round(every / bare, 3))

  learner_seconds = _train_figure("train", train_config, bare)
  if _OVERLAP.value:
    _train_figure("train_policy_lag", _train_config(base.task, LAG), bare, LAG, learner_seconds)
  if against_config is not None:
    _train_figure("train_against", against_config, bare, against, learner_seconds)
  if _PEERS.value:
    emit_peer_sb3(train_config, bare)


def _train_figure(name: str, config, bare: float, settings: dict | None = None,
                  reference_seconds: float | None = None) -> float:
  """Trains, prints the figure and returns the learner's seconds per iteration; with
  `reference_seconds` (train's), also their ratio to these."""
  import tempfile  # pylint: disable=g-import-not-at-top
  with tempfile.TemporaryDirectory() as run_dir:
    before = _cpu_times()
    result = bench_train(config, run_dir)
    steal = _steal_since(before)
  extra = {} if settings is None else {
      "settings": settings,
      "learner_ratio": round(reference_seconds / result["learner_seconds"], 3)}
  runtime = resolve(config).runtime  # What train chose (the same machine, the same rule).
  _emit(name=name, task=config.task, method=config.method, steps=result["steps"],
        sps=round(result["sps"], 1), ratio_to_env_step=round(result["sps"] / bare, 3),
        cores=os.cpu_count(), layout=runtime.layout, actors=runtime.num_actors,
        learner_threads=runtime.learner_threads,
        learner_seconds_per_iteration=round(result["learner_seconds"], 4),
        batch=config.ppo.num_envs * config.ppo.unroll_length, cpu_steal=steal, **extra)
  return result["learner_seconds"]


def _train_config(task: str, settings: dict):
  config = get_base_config()
  config.task, config.steps = task, _TRAIN_STEPS.value
  config.method = _METHOD.value
  if _LEARNER_THREADS.value is not None:
    config.runtime.learner_threads = _LEARNER_THREADS.value
  config.eval.every_steps = 0
  config.checkpoint.every_steps = 0
  _apply(config, _set_settings(), "--set")
  _apply(config, settings, "--train_against")
  return validate(config)


def _apply(config, settings: dict, flag: str) -> None:
  """Sets each key=value of `settings` (given by `flag`) on the config: an existing field."""
  config.lock()  # A setting must name an existing field, not add one.
  for key, value in settings.items():
    try:
      config.update_from_flattened_dict({key: value})
    except (KeyError, AttributeError):
      raise UserError(f"{flag}={key}=...: no such config field") from None
    except (TypeError, ValueError) as e:
      raise UserError(f"{flag}={key}={value!r}: {e}") from None


@functools.cache
def _set_settings() -> dict:
  """--set's settings, parsed once for every configuration they apply to."""
  return _settings(_SET.value)


def _settings(items: list[str]) -> dict:
  """key=value texts as a flat dict of Python values (numbers, booleans, tuples parsed)."""
  import ast  # pylint: disable=g-import-not-at-top
  from rlff.experiments.sweep import parse_setting  # pylint: disable=g-import-not-at-top
  settings = {}
  for item in items:
    key, text = parse_setting(item)
    if text.lower() in ("true", "false"):  # As run.py's --config.<field>=false reads it.
      settings[key] = text.lower() == "true"
      continue
    try:
      settings[key] = ast.literal_eval(text)
    except (ValueError, SyntaxError):
      settings[key] = text
  return settings


def _main_closing_the_pool(argv):
  try:
    main(argv)
  finally:
    if _POOL:
      _POOL.pop().shutdown()


if __name__ == "__main__":
  cli.run(_main_closing_the_pool)
