"""The batched physics path: B environments of one task stepped as one, the same values as
rlff's stacks bit for bit, much faster per core (docs/performance.md).

  ported.py      what the two families share: gathering MjData arrays, the sparse reward over
                 the batch (SparseReward's vectorized form), resets and states left to the stacks
  suite.py       dm_control's suite tasks: dm_control's own MuJoCo calls
  suite_ports.py walker, cheetah, hopper, humanoid: observations and rewards over a batch
  gym.py         Gymnasium's MuJoCo tasks: the calls of their do_simulation
  gym_ports.py   HalfCheetah, Hopper, Walker2d, Humanoid (v5)

Private attributes of dm_control and Gymnasium are read through rlff/envs/private.py only.
`batch_of` is the one entry: any other task is stepped one environment at a time.
"""

from absl import logging

from rlff.envs.lockstep import EnvironmentBatch
from rlff.envs.batched.gym import gym_batch
from rlff.envs.batched.suite import suite_batch


def batch_of(envs: list, alpha: int = 1, sparse_mode: str = "accumulate") -> EnvironmentBatch:
  """The batched physics path where every environment is rlff's stack of a task with a port
  and the port's first observations agree with the task's; the environments stepped one by one
  otherwise (logged when a port disagrees). A port that cannot lay out these environments'
  observations raises NotImplementedError while the batch is built: the same fallback.
  `alpha` and `sparse_mode` are the sparsity the environments were built with (make_batch
  passes the ones it built them with); the batched path delivers their sparse reward itself."""
  try:
    batch = suite_batch(envs, (alpha, sparse_mode)) or gym_batch(envs, (alpha, sparse_mode))
  except NotImplementedError:
    batch = None
  if batch is None:
    return EnvironmentBatch(envs)
  if not batch.agrees_with_stacks():
    logging.warning("%s: the batched physics path disagrees with the task here; stepping the "
                    "environments one by one", type(batch.port).__name__)
    return EnvironmentBatch(envs)
  return batch
