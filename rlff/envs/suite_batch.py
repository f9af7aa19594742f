"""A batch of suite environments whose physics is stepped with MuJoCo's own API and whose
observations, rewards and sparse rewards are array operations over the batch.

Why: most of a suite step is Python around the physics (observation dicts, named indexing,
per-environment reward arithmetic on scalars). Here each environment costs a control write,
the three MuJoCo calls dm_control's step makes and a copy of the MjData arrays its task reads;
the rest is done once for the batch by the task's port (rlff/envs/suite_ports.py).

Identity with dm_control: the physics calls are dm_control's own sequence (legacy step:
mj_step2, mj_step(n - 1), mj_step1, so MjData ends in the state dm_control leaves it in); the
observations and rewards are the suite's formulas on the same arrays; resets, seeding and
`get_state`/`set_state` go through the environments' own stacks. The counters the stacks keep
(dm_control's step count, the sparse wrapper's window) live here in arrays while stepping and
are written back before any state leaves, read again after any state arrives.
"""

import mujoco
import numpy as np
from absl import logging

from rlff.envs.batch import BatchStep, EnvironmentBatch
from rlff.envs.flatten import FlattenObservation
from rlff.envs.sparse import SparseReward
from rlff.envs.suite import SuiteEnvironment
from rlff.envs.suite_ports import port_for


def _layers(env):
  """(sparse wrapper, dm_control environment) of rlff's suite stack, or None for another."""
  if not isinstance(env, FlattenObservation) or not isinstance(env.environment, SparseReward):
    return None
  suite = env.environment.environment
  if not isinstance(suite, SuiteEnvironment):
    return None
  return env.environment, suite.environment


def batch_of(envs: list) -> EnvironmentBatch:
  """The batched physics path where every environment is a suite stack with a port whose
  first observations agree with the stacks'; the one-by-one path otherwise (logged)."""
  layers = [_layers(env) for env in envs]
  if any(layer is None for layer in layers):
    return EnvironmentBatch(envs)
  control = layers[0][1]
  port = port_for(control.task)
  rk4 = control.physics.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
  if port is None or rk4 or type(control.task).get_termination is not _base_termination():
    return EnvironmentBatch(envs)
  try:
    batch = SuiteBatch(envs, layers, port)
  except NotImplementedError:
    return EnvironmentBatch(envs)
  if not batch.agrees_with_stacks():
    logging.warning("%s: the batched physics path disagrees with dm_control here; stepping "
                    "the environments one by one", type(control.task).__name__)
    return EnvironmentBatch(envs)
  return batch


def _base_termination():
  from dm_control.suite import base  # pylint: disable=g-import-not-at-top
  return base.Task.get_termination  # Never ends an episode: only the time limit does.


class SuiteBatch(EnvironmentBatch):
  """Suite stacks (FlattenObservation(SparseReward(SuiteEnvironment))) stepped as one."""

  def __init__(self, envs: list, layers: list, port_class):
    super().__init__(envs)
    from dm_control.utils import rewards  # pylint: disable=g-import-not-at-top
    self._rewards = rewards
    self._sparse = [sparse for sparse, _ in layers]
    self._control = [control for _, control in layers]
    physics = [control.physics for control in self._control]
    self.port = port_class(physics[0], self._control[0].task)
    if tuple(key for key, _ in envs[0].layout) != self.port.keys:
      raise NotImplementedError("observation keys differ from the port's")
    self._models = [p.model.ptr for p in physics]
    self._datas = [p.data.ptr for p in physics]
    self._legacy = all(p.legacy_step for p in physics)
    first = self._control[0]
    self._substeps, self._limit = first._n_sub_steps, first._step_limit  # pylint: disable=protected-access
    self.alpha, self.mode = self._sparse[0].alpha, self._sparse[0].mode
    # Views into each MjData (stable for its lifetime) and the batch arrays they are copied to.
    self._ctrl = [d.ctrl for d in self._datas]
    self._views = [[getattr(d, name) for name in self.port.fields] for d in self._datas]
    # MuJoCo's warning counters: dm_control raises PhysicsError when a step raises one.
    self._warning_views = [p._warnings for p in physics]  # pylint: disable=protected-access
    self._warnings = np.stack(self._warning_views)
    self._gathered = {name: np.empty((len(envs), *getattr(self._datas[0], name).shape))
                      for name in self.port.fields}
    self._pull(range(len(envs)))

  # --- The counters the stacks keep, mirrored in arrays while stepping. ---

  def _pull(self, indices) -> None:
    if not hasattr(self, "_count"):
      n = len(self.envs)
      self._count, self._steps = np.zeros(n, np.int64), np.zeros(n, np.int64)
      self._accumulated = np.zeros(n, np.float64)
    for i in indices:
      self._count[i] = self._control[i]._step_count  # pylint: disable=protected-access
      self._steps[i], self._accumulated[i] = self._sparse[i]._steps, self._sparse[i]._accumulated  # pylint: disable=protected-access

  def _push(self) -> None:
    for i, (control, sparse) in enumerate(zip(self._control, self._sparse)):
      control._step_count = int(self._count[i])  # pylint: disable=protected-access
      sparse._steps, sparse._accumulated = int(self._steps[i]), float(self._accumulated[i])  # pylint: disable=protected-access

  # --- Stepping. ---

  def _observe(self) -> tuple[np.ndarray, np.ndarray]:
    """(observations [B, O] float32, dense rewards [B]) of the current physics states."""
    gathered = self._gathered
    for i, views in enumerate(self._views):
      for name, view in zip(self.port.fields, views):
        gathered[name][i] = view
    return self.port.observe(gathered).astype(np.float32), self.port.reward(gathered,
                                                                            self._rewards)

  def agrees_with_stacks(self) -> bool:
    """Whether the port's observations of the current states are the stacks' own."""
    expected = np.stack([env._flatten(control.task.get_observation(control.physics))  # pylint: disable=protected-access
                         for env, control in zip(self.envs, self._control)])
    return np.array_equal(self._observe()[0], expected)

  def step(self, actions: np.ndarray) -> BatchStep:
    n_rest = self._substeps - 1
    for model, data, ctrl, action in zip(self._models, self._datas, self._ctrl, actions):
      np.copyto(ctrl, action)
      if self._legacy:  # dm_control's Physics.step(n) with up-to-date positions/velocities.
        mujoco.mj_step2(model, data)
        if n_rest:
          mujoco.mj_step(model, data, n_rest)
        mujoco.mj_step1(model, data)
      else:
        mujoco.mj_step(model, data, self._substeps)
    next_obs, dense = self._observe()
    warnings = np.stack(self._warning_views)
    if (warnings > self._warnings).any():
      from dm_control.rl import control  # pylint: disable=g-import-not-at-top
      raise control.PhysicsError("Physics state is invalid: MuJoCo raised a warning")
    self._warnings = warnings
    self._count += 1
    last = self._count >= self._limit
    reward = self._sparse_reward(dense, last)
    obs = next_obs
    if last.any():
      obs = next_obs.copy()
      for i in np.flatnonzero(last):
        obs[i] = self.envs[i].reset().observation
      self._pull(np.flatnonzero(last))
    return BatchStep(next_obs, obs, reward, dense, np.ones(len(self.envs)), last)

  def _sparse_reward(self, dense: np.ndarray, last: np.ndarray) -> np.ndarray:
    """rlff.envs.sparse.sparse_reward over the batch."""
    self._steps += 1
    window_end = self._steps % self.alpha == 0
    if self.mode == "sample":
      return np.where(window_end, dense, 0.0)
    self._accumulated += dense
    deliver = window_end | last
    reward = np.where(deliver, self._accumulated, 0.0)
    self._accumulated[deliver] = 0.0
    return reward

  def reset(self) -> np.ndarray:
    obs = super().reset()
    self._pull(range(len(self.envs)))
    return obs

  def get_state(self) -> list[dict]:
    self._push()
    return super().get_state()

  def set_state(self, states: list[dict]) -> None:
    super().set_state(states)
    self._pull(range(len(self.envs)))
