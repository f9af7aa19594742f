"""The batched path for dm_control's suite: each environment's physics advanced with the
MuJoCo calls dm_control's step makes, observations and rewards from the task's port.

Why: most of a suite step is Python around the physics (observation dicts, named indexing,
per-environment reward arithmetic on scalars). Here each environment costs a control write,
three MuJoCo calls and a copy of the MjData arrays its task reads; the rest is done once for
the batch (suite_ports.py, ported.py's PortedBatch).

Identity with dm_control: the calls are dm_control's legacy step (mj_step2, mj_step(n - 1),
mj_step1, so MjData ends in the state dm_control leaves it in), a new MuJoCo warning raises
dm_control's PhysicsError as its step does, and the observations and rewards are the suite's
formulas on the same arrays. tests/envs/batched/test_suite.py checks them bit for bit.
"""

import mujoco
import numpy as np

from rlff.envs import private
from rlff.envs.batched.ported import PortedBatch, stack_layers
from rlff.envs.batched.suite_ports import port_for
from rlff.envs.suite import SuiteEnvironment


def suite_batch(envs: list, sparsity: tuple[int, str]) -> "SuiteBatch | None":
  """A SuiteBatch of `envs` when they are all suite stacks of a task with a port, else None."""
  layers = [stack_layers(env, SuiteEnvironment) for env in envs]
  if any(layer is None for layer in layers):
    return None
  layers = [(sparse, suite.environment) for sparse, suite in layers]  # dm_control's own.
  from dm_control.suite import base
  control = layers[0][1]
  port = port_for(control.task)
  rk4 = control.physics.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
  # Only the time limit ends these tasks' episodes (the base class's termination).
  if port is None or rk4 or type(control.task).get_termination is not base.Task.get_termination:
    return None
  return SuiteBatch(envs, layers, port, sparsity)


class SuiteBatch(PortedBatch):
  """Suite stacks (FlattenObservation(SparseReward(SuiteEnvironment))) stepped as one."""

  def __init__(self, envs: list, layers: list, port_class, sparsity: tuple[int, str]):
    self._control = [control for _, control in layers]
    physics = [control.physics for control in self._control]
    first = self._control[0]
    self._substeps = private.substeps(first)
    self._models = [p.model.ptr for p in physics]
    self._legacy = all(p.legacy_step for p in physics)
    # MuJoCo's warning counters: dm_control raises PhysicsError when a step raises one.
    self._warning_views = [private.warning_counts(p) for p in physics]
    self._warnings = np.concatenate(self._warning_views)  # [B * warning kinds]
    self._warnings_now = np.empty_like(self._warnings)
    super().__init__(envs, [sparse for sparse, _ in layers], [p.data.ptr for p in physics],
                     port_class(physics[0], first.task), private.step_limit(first), sparsity)

  def _step_count(self, i: int) -> int:
    return private.step_count(self._control[i])

  def _set_step_count(self, i: int, count: int) -> None:
    private.set_step_count(self._control[i], count)

  def agrees_with_stacks(self) -> bool:
    """Whether the port's observations of the current states are the tasks' own."""
    expected = np.stack([env.flatten(control.task.get_observation(control.physics))
                         for env, control in zip(self.envs, self._control)])
    return np.array_equal(self.observation_now(), expected)

  def _advance(self, actions: np.ndarray) -> None:
    n_rest = self._substeps - 1
    for model, data, ctrl, action in zip(self._models, self._datas, self._ctrl, actions):
      ctrl[:] = action  # The task's before_step, physics.set_control(action) (its np.copyto).
      if self._legacy:  # dm_control's Physics.step(n) with up-to-date positions/velocities.
        mujoco.mj_step2(model, data)
        if n_rest:
          mujoco.mj_step(model, data, n_rest)
        mujoco.mj_step1(model, data)
      else:
        mujoco.mj_step(model, data, self._substeps)
    warnings = np.concatenate(self._warning_views, out=self._warnings_now)
    if (warnings > self._warnings).any():
      from dm_control.rl import control
      raise control.PhysicsError("Physics state is invalid: MuJoCo raised a warning")
    self._warnings, self._warnings_now = warnings, self._warnings
