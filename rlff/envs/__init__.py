"""Task families behind dm_env wrappers: dm_control's suite (`walker-walk`) and Gymnasium's
MuJoCo tasks (`Walker2d-v5`), told apart by their names.

`make_environment` is the one place that decides the wrapper stack, so every actor, evaluator and
data collector sees the same environment for the same config.
"""

from dm_control.rl.control import PhysicsError

from rlff.envs import gymnasium_tasks
from rlff.envs.lockstep import BatchStep, EnvironmentBatch
from rlff.envs.batched import batch_of
from rlff.envs.flatten import FlattenObservation
from rlff.envs.sparse import SparseReward
from rlff.envs.suite import SuiteEnvironment, load, parse_task
from rlff.envs.wrapper import EnvironmentWrapper


# PhysicsError: what every environment here raises when its physics diverges (dm_control's own;
# the batched ports raise it where dm_control's step would). A run stops on it with one line.


def is_gymnasium(task: str) -> bool:
  return gymnasium_tasks.looks_like_gymnasium(task)


def check_task(task: str) -> None:
  """A UserError listing the choices unless `task` names a task of either family."""
  if is_gymnasium(task):
    gymnasium_tasks.check_task(task)
  else:
    parse_task(task)


def make_environment(task: str, seed: int, alpha: int = 1, sparse_mode: str = "accumulate",
                     terminate_when_unhealthy: bool = True):
  """Task -> sparse reward (the latest step's dense reward in `env.dense_reward`) -> one flat
  float32 vector.
  `terminate_when_unhealthy` is for Gymnasium tasks that end when the robot falls."""
  if is_gymnasium(task):
    env = gymnasium_tasks.GymnasiumEnvironment(task, seed, terminate_when_unhealthy)
  else:
    env = load(task, seed)
  env = SparseReward(env, alpha=alpha, mode=sparse_mode)
  return FlattenObservation(env)


def make_batch(task: str, seeds: list[int], alpha: int = 1, sparse_mode: str = "accumulate",
               terminate_when_unhealthy: bool = True) -> EnvironmentBatch:
  """One environment per seed (`make_environment`'s keywords), stepped as one batch: the
  batched physics path (rlff/envs/batched/) for the tasks that have a port, given the same
  sparsity; one by one for the rest."""
  envs = [make_environment(task, seed, alpha, sparse_mode, terminate_when_unhealthy)
          for seed in seeds]
  return batch_of(envs, alpha, sparse_mode)


__all__ = ["BatchStep", "EnvironmentBatch", "EnvironmentWrapper", "FlattenObservation",
           "PhysicsError", "SparseReward", "SuiteEnvironment", "batch_of", "check_task",
           "is_gymnasium", "load", "make_batch", "make_environment", "parse_task"]
