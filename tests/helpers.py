"""Small configs for fast end-to-end tests."""

import csv
import pathlib

import torch

from configs.base import get_base_config
from rlff.failures import generators
from rlff.training import checkpoint
from rlff.training.config import validate
from rlff.training.train import train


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


def final_agent_state(run_dir) -> dict:
  """The agent's state in the run's newest checkpoint."""
  state = checkpoint.load(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints"))
  return state["learner"]["agent"]


def assert_resume_is_exact(test, config, between=lambda run_dir: None) -> str:
  """A run of `config` stopped after iteration 3 (`between` sees its directory) and resumed
  ends as the same run straight through, metrics and agent to the last bit; returns the
  straight run's directory."""
  straight = test.create_tempdir().full_path
  train(config, straight, tensorboard=False)
  interrupted = test.create_tempdir().full_path
  result = train(config, interrupted, tensorboard=False,
                 callback=lambda row: row["iteration"] == 3)
  test.assertTrue(result["stopped"])
  between(interrupted)
  train(config, interrupted, resume=True, tensorboard=False)
  test.assertEqual(read_metrics(straight), read_metrics(interrupted))
  a, b = final_agent_state(straight), final_agent_state(interrupted)
  for key in a:
    torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)
  return straight
