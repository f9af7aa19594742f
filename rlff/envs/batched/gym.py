"""The batched path for Gymnasium's MuJoCo tasks: each environment's physics advanced with the
calls the task's `do_simulation` makes (a control write, mj_step over the frame skip,
mj_rnePostConstraint), observations, rewards and terminations from its port
(gym_ports.py). Resets, seeding and states stay the task adapter's own
(rlff/envs/gymnasium_tasks.py); the time limit's step count is mirrored while stepping.
"""

import mujoco
import numpy as np

from rlff.envs import private
from rlff.envs.batched.gym_ports import port_for
from rlff.envs.batched.ported import PortedBatch, stack_layers
from rlff.envs.gymnasium_tasks import GymnasiumEnvironment


def gym_batch(envs: list, sparsity: tuple[int, str]) -> "GymBatch | None":
  """A GymBatch of `envs` when they are all Gymnasium stacks of a task with a port, else None."""
  layers = [stack_layers(env, GymnasiumEnvironment) for env in envs]
  if any(layer is None for layer in layers) or layers[0][1].time_limit is None:
    return None
  kinds = {type(adapter.env.unwrapped) for _, adapter in layers}
  port = port_for(layers[0][1].env.unwrapped) if len(kinds) == 1 else None
  if port is None:
    return None
  return GymBatch(envs, layers, port, sparsity)


class GymBatch(PortedBatch):
  """Gymnasium stacks (FlattenObservation(SparseReward(GymnasiumEnvironment))) stepped as one."""

  def __init__(self, envs: list, layers: list, port, sparsity: tuple[int, str]):
    self._adapters = [adapter for _, adapter in layers]
    inner = [adapter.env.unwrapped for adapter in self._adapters]
    self._models, self._skip = [u.model for u in inner], inner[0].frame_skip
    self._inner = inner
    super().__init__(envs, [sparse for sparse, _ in layers], [u.data for u in inner], port,
                     private.max_episode_steps(self._adapters[0].time_limit), sparsity)

  def _step_count(self, i: int) -> int:
    return private.elapsed_steps(self._adapters[i].time_limit)

  def _set_step_count(self, i: int, count: int) -> None:
    private.set_elapsed_steps(self._adapters[i].time_limit, count)

  def agrees_with_stacks(self) -> bool:
    """Whether the port's observations of the current states are the tasks' own."""
    expected = np.stack([private.gym_observation(u) for u in self._inner]).astype(np.float32)
    return np.array_equal(self.observation_now(), expected)

  def _advance(self, actions: np.ndarray) -> None:
    for model, data, ctrl, action in zip(self._models, self._datas, self._ctrl, actions):
      ctrl[:] = action
      mujoco.mj_step(model, data, nstep=self._skip)
      mujoco.mj_rnePostConstraint(model, data)
