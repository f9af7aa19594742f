"""B environments of one task stepped as one: a batch of actions in, batched arrays out.

This is the actor's hot loop. `EnvironmentBatch` steps any stack of rlff's wrappers one
environment at a time; tasks with a port (rlff/envs/batched/) step the physics with MuJoCo's
own API and compute observations and rewards with array operations over the batch, the same
values as the stacks. Either way an episode that ends is reset at once (the step
returns both the final observation and the one to act on next), and the batch's state is the
list of its environments' own states, so checkpoints and actor counts do not depend on the path.
"""

import math
from typing import NamedTuple

import numpy as np



class BatchStep(NamedTuple):
  next_observation: np.ndarray  # [B, O] float32: what the step produced (the final one at an end).
  observation: np.ndarray       # [B, O] float32: what to act on next (a reset's, after an end).
  reward: np.ndarray            # [B] float64: the (sparse) reward the agent gets.
  dense_reward: np.ndarray      # [B] float64: the task's own reward, for logging.
  discount: np.ndarray          # [B] float64.
  last: np.ndarray              # [B] bool: the episode ended with this step.
  # [B] float64: the task's forward reward term (Gymnasium's `reward_forward`: standing is not
  # walking on a task that pays each step alive), NaN where the task has none.
  forward_reward: np.ndarray


class EnvironmentBatch:
  """Any environments (rlff's flat, sparse-reward stacks), stepped one after the other."""

  def __init__(self, envs: list):
    if not envs:
      raise ValueError("a batch needs at least one environment")
    self.envs = list(envs)
    # Whether the task has a forward term (Gymnasium's), asked once: through the stack's
    # wrappers a missing attribute costs an exception a lookup.
    self._has_forward = hasattr(self.envs[0], "forward_reward")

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
    rewards, dense, discounts, lasts, forward = [], [], [], [], []
    for i, (env, action) in enumerate(zip(self.envs, actions)):
      timestep = env.step(action)
      next_obs[i] = timestep.observation
      rewards.append(timestep.reward)
      dense.append(env.dense_reward)  # The sparse wrapper's, through the stack.
      if self._has_forward:
        forward.append(env.forward_reward)
      discounts.append(timestep.discount)
      lasts.append(timestep.last())
      obs[i] = env.reset().observation if lasts[-1] else timestep.observation
    return BatchStep(next_obs, obs, np.array(rewards, np.float64), np.array(dense, np.float64),
                     np.array(discounts, np.float64), np.array(lasts, bool),
                     np.array(forward, np.float64) if self._has_forward else np.full(n, math.nan))

  def save(self) -> list[dict]:
    return [env.save() for env in self.envs]

  def restore(self, states: list[dict]) -> None:
    for env, state in zip(self.envs, states, strict=True):
      env.restore(state)

  def close(self) -> None:
    for env in self.envs:
      env.close()
