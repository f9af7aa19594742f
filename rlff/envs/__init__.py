"""Task families behind dm_env wrappers: dm_control's suite (`walker-walk`) and Gymnasium's
MuJoCo tasks (`Walker2d-v5`), told apart by their names.

`make_environment` is the one place that decides the wrapper stack, so every actor, evaluator and
data collector sees the same environment for the same config.
"""

from absl import logging

from rlff.envs import gymnasium_tasks
from rlff.envs.batch import BatchStep, EnvironmentBatch
from rlff.envs.flatten import FlattenObservation
from rlff.envs.sparse import SparseReward
from rlff.envs.suite import SuiteEnvironment, load, parse_task
from rlff.envs.gym_batch import gym_batch
from rlff.envs.suite_batch import suite_batch
from rlff.envs.wrapper import EnvironmentWrapper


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


def batch_of(envs: list) -> EnvironmentBatch:
  """The batched physics path where every environment is rlff's stack of a task with a port
  (rlff/envs/suite_ports.py, gym_ports.py) and the port's first observations agree with the
  task's; the environments stepped one by one otherwise (logged when a port disagrees)."""
  batch = suite_batch(envs) or gym_batch(envs)
  if batch is None:
    return EnvironmentBatch(envs)
  if not batch.agrees_with_stacks():
    logging.warning("%s: the batched physics path disagrees with the task here; stepping the "
                    "environments one by one", type(batch.port).__name__)
    return EnvironmentBatch(envs)
  return batch


def make_batch(task: str, seeds: list[int], **kwargs) -> EnvironmentBatch:
  """One environment per seed (`make_environment`'s keywords), stepped as one batch: the
  batched physics path for the suite tasks that have a port, one by one for the rest."""
  return batch_of([make_environment(task, seed, **kwargs) for seed in seeds])


__all__ = ["BatchStep", "EnvironmentBatch", "EnvironmentWrapper", "FlattenObservation",
           "SparseReward", "SuiteEnvironment", "batch_of", "check_task",
           "is_gymnasium", "load", "make_batch", "make_environment", "parse_task"]
