"""Small configs for fast end-to-end tests."""

import csv
import pathlib

from configs.base import get_base_config
from rlff.failures import generators
from rlff.training.config import validate


ROOT = pathlib.Path(__file__).resolve().parents[1]  # The checkout.
# launch/sweep.py's and launch/bench.py's setting for the eager update: the tests' subprocess
# runs skip compiling the step in every process (the compiled step has its own tests).
EAGER = "--set=runtime.compiled_update=false"


def small_set(episodes=2, seed=0, task="cartpole-balance"):
  """A tiny demonstration set (a random policy's episodes), for format and method tests."""
  return generators.random_policy(task, episodes, seed)


def tiny_config(**overrides):
  config = get_base_config()
  config.task = "cartpole-balance"
  config.method = "ppo"
  config.ppo.num_envs = 4
  config.ppo.unroll_length = 32
  config.ppo.num_minibatches = 2
  config.ppo.epochs = 2
  config.runtime.kind = "inprocess"
  config.runtime.num_actors = 2
  config.runtime.learner_threads = 1
  config.runtime.compiled_update = False  # Eager: the same digits on every processor.
  config.steps = 4 * 32 * 6
  config.eval.every_steps = 256
  config.eval.episodes = 1  # Evaluations were half of a tiny run; one episode checks the same.
  config.checkpoint.every_steps = 256
  for key, value in overrides.items():
    node = config
    *path, last = key.split(".")
    for name in path:
      node = node[name]
    node[last] = value
  return validate(config)


def read_metrics(run_dir, drop=("wall_time", "perf/")):
  """metrics.csv's rows without the timing columns (wall_time and every perf/* column)."""
  timing = lambda key: any(key == d or (d.endswith("/") and key.startswith(d)) for d in drop)
  with open(f"{run_dir}/metrics.csv", newline="") as f:
    return [{k: v for k, v in row.items() if not timing(k)} for row in csv.DictReader(f)]
