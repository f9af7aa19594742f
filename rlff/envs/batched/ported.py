"""The batched path's common part: B environments' physics advanced with MuJoCo's own calls,
observations, rewards and terminations computed over the batch by the task's port.

A subclass (suite.SuiteBatch, gym.GymBatch) advances the physics (`_advance`) and keeps the time
limit's step count; the port turns the MjData arrays it names, gathered over the batch, into
observations, rewards and terminations; the sparse reward is SparseReward's own vectorized form
(rlff.envs.sparse.SparseRewardBatch), given the sparsity (alpha, mode) the batch was built
with. Resets, seeding and states stay the stacks' own: the
counters (the time limit's, the sparse wrapper's) live in arrays while stepping, are written
back before a state leaves (`_push`) and read again after one arrives (`_pull`), so
checkpoints and actor counts do not depend on the path.
"""

import numpy as np

from rlff.envs.lockstep import BatchStep, EnvironmentBatch
from rlff.envs.flatten import FlattenObservation
from rlff.envs.sparse import SparseReward, SparseRewardBatch


def stack_layers(env, inner_type):
  """(sparse wrapper, inner environment) of rlff's stack FlattenObservation(SparseReward(inner))
  when the inner environment is an `inner_type`, else None: what a batched path may take."""
  if not isinstance(env, FlattenObservation) or not isinstance(env.environment, SparseReward):
    return None
  inner = env.environment.environment
  return (env.environment, inner) if isinstance(inner, inner_type) else None


class PortedBatch(EnvironmentBatch):
  """What SuiteBatch and GymBatch share (see the module docstring)."""

  def __init__(self, envs: list, sparse_wrappers: list, datas: list, port, limit: int,
               sparsity: tuple[int, str]):
    super().__init__(envs)
    self._sparse = SparseRewardBatch(sparse_wrappers, *sparsity)
    self._datas, self.port, self._limit = datas, port, limit
    if tuple(key for key, _ in envs[0].layout) != port.keys:
      raise NotImplementedError("observation keys differ from the port's")
    n = len(envs)
    # Views into each MjData (stable for its lifetime) and the batch arrays they are copied to.
    self._ctrl = [d.ctrl for d in datas]
    self._views = [[getattr(d, name) for name in port.fields] for d in datas]
    self._gathered = {name: np.empty((n, *getattr(datas[0], name).shape)) for name in port.fields}
    # Each field's views of all environments, and its batch array seen as their concatenation
    # ([B * rows, ...]): one C call copies a field for the whole batch.
    self._field_views = [[views[k] for views in self._views] for k in range(len(port.fields))]
    self._field_outs = [self._gathered[name].reshape(-1, *self._gathered[name].shape[2:])
                        for name in port.fields]
    self._count = np.zeros(n, np.int64)
    self._forward = getattr(port, "forward", None)  # Gymnasium's ports have the term.
    self._pull(range(n))

  # --- What a subclass provides. ---

  def _advance(self, actions: np.ndarray) -> None:
    raise NotImplementedError

  def _step_count(self, i: int) -> int:
    raise NotImplementedError

  def _set_step_count(self, i: int, count: int) -> None:
    raise NotImplementedError

  # --- Counters. ---

  def _pull(self, indices) -> None:
    indices = list(indices)
    self._sparse.pull(indices)
    for i in indices:
      self._count[i] = self._step_count(i)
      self._gather(i)

  def _push(self) -> None:
    self._sparse.push()
    for i in range(len(self.envs)):
      self._set_step_count(i, int(self._count[i]))

  # --- Stepping. ---

  def _gather(self, i: int) -> None:
    for name, view in zip(self.port.fields, self._views[i]):
      self._gathered[name][i] = view

  def _gather_all(self) -> dict:
    for views, out in zip(self._field_views, self._field_outs):
      np.concatenate(views, out=out)
    return self._gathered

  def observation_now(self) -> np.ndarray:
    """The port's observations [B, O] float32 of the current states."""
    return self.port.observe(self._gather_all()).astype(np.float32)

  def step(self, actions: np.ndarray) -> BatchStep:
    before = self.port.before(self._gathered)
    self._advance(actions)
    gathered = self._gather_all()
    next_obs = self.port.observe(gathered).astype(np.float32)
    dense = self.port.reward(gathered, before, actions)
    forward = (self._forward(gathered, before) if self._forward is not None
               else np.full(len(self.envs), np.nan))
    terminated = self.port.terminated(gathered)
    self._count += 1
    last = terminated | (self._count >= self._limit)
    reward = self._sparse.step(dense, last)
    obs = next_obs
    if last.any():
      obs = next_obs.copy()
      ended = np.flatnonzero(last)
      for i in ended:
        obs[i] = self.envs[i].reset().observation
      self._pull(ended)
    return BatchStep(next_obs, obs, reward, dense, np.where(terminated, 0.0, 1.0), last, forward)

  def reset(self) -> np.ndarray:
    obs = super().reset()
    self._pull(range(len(self.envs)))
    return obs

  def save(self) -> list[dict]:
    self._push()
    return super().save()

  def restore(self, states: list[dict]) -> None:
    super().restore(states)
    self._pull(range(len(self.envs)))
