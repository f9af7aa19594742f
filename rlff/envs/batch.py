"""B environments of one task stepped as one: a batch of actions in, batched arrays out.

This is the actor's hot loop. `EnvironmentBatch` steps any stack of rlff's wrappers one
environment at a time; tasks with a port (rlff/envs/suite_batch.py) step the physics with
MuJoCo's own API and compute observations and rewards with array operations over the batch,
the same values as the stacks. Either way an episode that ends is reset at once (the step
returns both the final observation and the one to act on next), and the batch's state is the
list of its environments' own states, so checkpoints and actor counts do not depend on the path.
"""

from typing import NamedTuple

import numpy as np

from rlff.envs.flatten import FlattenObservation
from rlff.envs.sparse import SparseReward, sparse_rewards


class BatchStep(NamedTuple):
  next_observation: np.ndarray  # [B, O] float32: what the step produced (the final one at an end).
  observation: np.ndarray       # [B, O] float32: what to act on next (a reset's, after an end).
  reward: np.ndarray            # [B] float64: the (sparse) reward the agent gets.
  dense_reward: np.ndarray      # [B] float64: the task's own reward, for logging.
  discount: np.ndarray          # [B] float64.
  last: np.ndarray              # [B] bool: the episode ended with this step.


class EnvironmentBatch:
  """Any environments (rlff's flat, sparse-reward stacks), stepped one after the other."""

  def __init__(self, envs: list):
    if not envs:
      raise ValueError("a batch needs at least one environment")
    self.envs = list(envs)

  def __len__(self) -> int:
    return len(self.envs)

  def action_spec(self):
    return self.envs[0].action_spec()

  def observation_spec(self):
    return self.envs[0].observation_spec()

  def reset(self) -> np.ndarray:
    """Starts a new episode everywhere; the first observations [B, O]."""
    return np.stack([env.reset().observation for env in self.envs])

  def step(self, actions: np.ndarray) -> BatchStep:
    n = len(self.envs)
    next_obs = np.empty((n, *self.observation_spec().shape), np.float32)
    obs = np.empty_like(next_obs)
    # The step's scalars are gathered in lists and written at once: numpy's per-element writes
    # cost more than the lists.
    rewards, dense, discounts, lasts = [], [], [], []
    for i, (env, action) in enumerate(zip(self.envs, actions)):
      timestep = env.step(action)
      next_obs[i] = timestep.observation
      rewards.append(timestep.reward)
      dense.append(env.dense_reward)  # The sparse wrapper's, through the stack.
      discounts.append(timestep.discount)
      lasts.append(timestep.last())
      obs[i] = env.reset().observation if lasts[-1] else timestep.observation
    return BatchStep(next_obs, obs, np.array(rewards, np.float64), np.array(dense, np.float64),
                     np.array(discounts, np.float64), np.array(lasts, bool))

  def save(self) -> list[dict]:
    return [env.save() for env in self.envs]

  def restore(self, states: list[dict]) -> None:
    for env, state in zip(self.envs, states, strict=True):
      env.restore(state)

  def close(self) -> None:
    for env in self.envs:
      env.close()


def stack_layers(env, inner_type):
  """(sparse wrapper, inner environment) of rlff's stack FlattenObservation(SparseReward(inner))
  when the inner environment is an `inner_type`, else None: what a batched path may take."""
  if not isinstance(env, FlattenObservation) or not isinstance(env.environment, SparseReward):
    return None
  inner = env.environment.environment
  return (env.environment, inner) if isinstance(inner, inner_type) else None


class PortedBatch(EnvironmentBatch):
  """The batched path's common part: a subclass advances every environment's physics with
  MuJoCo's own calls (`_advance`); the task's port turns the MjData arrays it names, gathered
  over the batch, into observations, rewards and terminations; the sparse reward is computed
  here over the batch. Resets, seeding and states stay the stacks' own: the counters they keep
  (the time limit's step count, the sparse wrapper's window) live in arrays while stepping, are
  written back before a state leaves (`_push`) and read again after one arrives (`_pull`)."""

  def __init__(self, envs: list, sparse_wrappers: list, datas: list, port, limit: int):
    super().__init__(envs)
    self._sparse, self._datas, self.port, self._limit = sparse_wrappers, datas, port, limit
    self.alpha, self.mode = sparse_wrappers[0].alpha, sparse_wrappers[0].mode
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
    self._count, self._steps = np.zeros(n, np.int64), np.zeros(n, np.int64)
    self._accumulated = np.zeros(n, np.float64)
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
    for i in indices:
      self._count[i] = self._step_count(i)
      self._steps[i], self._accumulated[i] = self._sparse[i]._steps, self._sparse[i]._accumulated  # pylint: disable=protected-access
      self._gather(i)

  def _push(self) -> None:
    for i, sparse in enumerate(self._sparse):
      self._set_step_count(i, int(self._count[i]))
      sparse._steps, sparse._accumulated = int(self._steps[i]), float(self._accumulated[i])  # pylint: disable=protected-access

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
    terminated = self.port.terminated(gathered)
    self._count += 1
    last = terminated | (self._count >= self._limit)
    self._steps += 1
    reward, self._accumulated = sparse_rewards(dense, self._accumulated, self._steps, self.alpha,
                                               self.mode, last)
    obs = next_obs
    if last.any():
      obs = next_obs.copy()
      ended = np.flatnonzero(last)
      for i in ended:
        obs[i] = self.envs[i].reset().observation
      self._pull(ended)
    return BatchStep(next_obs, obs, reward, dense, np.where(terminated, 0.0, 1.0), last)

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
