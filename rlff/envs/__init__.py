"""dm_control suite tasks behind dm_env wrappers.

`make_environment` is the one place that decides the wrapper stack, so every actor, evaluator and
data collector sees the same environment for the same config.
"""

from rlff.envs.flatten import FlattenObservation
from rlff.envs.sparse import SparseReward, TimeStep
from rlff.envs.suite import load, parse_task, SuiteEnvironment
from rlff.envs.wrapper import EnvironmentWrapper


def make_environment(task: str, seed: int, alpha: int = 1, sparse_mode: str = "accumulate"):
  """Suite task -> sparse reward (dense kept in `TimeStep.dense_reward`) -> one flat float32 vector."""
  env = load(task, seed)
  env = SparseReward(env, alpha=alpha, mode=sparse_mode)
  return FlattenObservation(env)


__all__ = ["EnvironmentWrapper", "FlattenObservation", "SparseReward", "SuiteEnvironment", "TimeStep",
           "load", "make_environment", "parse_task"]
