"""Collection and end-to-end training:

  actor_1proc    one Actor (policy inference included) in this process;
  actor_allcores the process runtime's actors on every core (collection only);
  train          end-to-end training steps/s (collect + update; periodic evaluation and
                 checkpoints off), with the layout training picks on this machine;
  train_against  the same training with --train_against's settings, and `learner_ratio`,
                 train's learner seconds per iteration over these;
  train_policy_lag  the same with runtime.policy_lag=1 (the actors collect the next rollout
                 during the update), and its `learner_ratio`;
  ray            the Ray runtime's collection against the process runtime's, same actors and
                 environments, and the time per iteration it adds.
"""

import csv
import os
import pathlib
import tempfile
import time

import numpy as np

from benchmarks.report import cpu_times, emit, steal_since
from rlff.training.build import actor_plan, env_specs, make_agent
from rlff.training.config import resolve
from rlff.training.train import train
from rlff.runtime import make_runtime


def actors(config, seconds: float, kind: str) -> float:
  """Steps/s of the runtime's collection with the config's actors and environments."""
  obs_dim, act_dim = env_specs(config.task)
  variables = make_agent(config, obs_dim, act_dim).policy_variables()
  with make_runtime(kind, actor_plan(config, obs_dim, act_dim)) as runtime:
    runtime.collect(variables)  # Warm-up: process start, first episode resets.
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
      steps += runtime.collect(variables).num_steps
    return steps / (time.perf_counter() - start)


def emit_actors(one, every_config, single: float, every: float, figures: dict) -> None:
  bare, raw = figures["env_step"], figures["raw_mj_step"]
  emit(name="actor_1proc", task=one.task, envs=one.ppo.num_envs, sps=round(single, 1),
       ratio_to_env_step=round(single / bare, 3), ratio_to_raw_mj_step=round(single / raw, 3))
  emit(name="actor_allcores", task=one.task, actors=every_config.runtime.num_actors,
       envs=every_config.ppo.num_envs, sps=round(every, 1),
       ratio_to_env_step=round(every / bare, 3))


def ray(config, seconds: float, repeats: int) -> None:
  from rlff.runtime import ray_runtime
  ray_module = ray_runtime.import_ray()
  ray_runtime.connect(num_cpus=config.runtime.num_actors)
  try:
    local, remote = [], []
    for _ in range(repeats):
      local.append(actors(config, seconds, "processes"))
      remote.append(actors(config, seconds, "ray"))
  finally:
    ray_module.shutdown()
  local, remote = np.median(local), np.median(remote)
  batch = config.ppo.num_envs * config.ppo.unroll_length
  emit(name="ray", task=config.task, actors=config.runtime.num_actors, envs=config.ppo.num_envs,
       processes_sps=round(local, 1), ray_sps=round(remote, 1),
       ratio_to_processes=round(remote / local, 3),
       added_seconds_per_iteration=round(batch / remote - batch / local, 4), batch=batch)


def _train(config, run_dir) -> dict:
  """Steady-state rate: the median over iterations of perf/sps (collect + update), leaving out
  the last iteration (it evaluates) and the first (worker start-up)."""
  train(config, run_dir, tensorboard=False)
  with open(pathlib.Path(run_dir) / "metrics.csv", newline="") as f:
    rows = list(csv.DictReader(f))
  steady = rows[1:-1]
  return {"sps": float(np.median([float(row["perf/sps"]) for row in steady])),
          "steps": int(rows[-1]["step"]),
          "learner_seconds": float(np.median([float(r["perf/learner_seconds"]) for r in steady]))}


def train_figure(name: str, config, bare: float, settings: dict | None = None,
                 reference_seconds: float | None = None) -> float:
  """Trains, prints the figure and returns the learner's seconds per iteration; with
  `reference_seconds` (train's), also their ratio to these."""
  with tempfile.TemporaryDirectory() as run_dir:
    before = cpu_times()
    result = _train(config, run_dir)
    steal = steal_since(before)
  extra = {} if settings is None else {
      "settings": settings,
      "learner_ratio": round(reference_seconds / result["learner_seconds"], 3)}
  runtime = resolve(config).runtime  # What train chose (the same machine, the same rule).
  emit(name=name, task=config.task, method=config.method, steps=result["steps"],
       sps=round(result["sps"], 1), ratio_to_env_step=round(result["sps"] / bare, 3),
       cores=os.cpu_count(), layout=runtime.layout, actors=runtime.num_actors,
       learner_threads=runtime.learner_threads,
       learner_seconds_per_iteration=round(result["learner_seconds"], 4),
       batch=config.ppo.num_envs * config.ppo.unroll_length, cpu_steal=steal, **extra)
  return result["learner_seconds"]
