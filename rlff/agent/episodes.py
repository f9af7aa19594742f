"""Whole episodes of a fixed policy: evaluation, videos, expert and failure rollouts share this.

Environments are stepped in lockstep, one batched policy evaluation per step, until each has
ended (or `max_steps`). Actions are clipped to the action bounds in float32, as the actor does,
so an evaluated or recorded episode sees the actions a training episode would.
"""

from collections.abc import Callable

import numpy as np

# act(observations [B, obs_dim]) -> actions [B, act_dim]
Act = Callable[[np.ndarray], np.ndarray]
# on_step(env_index, observation, action, timestep) after each environment step.
OnStep = Callable[[int, np.ndarray, np.ndarray, object], None]


def policy_mean(agent) -> Act:
  """The agent's deterministic action: the policy mean, with its observation normalizer."""
  policy = agent.numpy_policy()
  policy.load(agent.policy_variables())
  return policy.mean


def action_bounds(env) -> tuple[np.ndarray, np.ndarray]:
  spec = env.action_spec()
  return spec.minimum.astype(np.float32), spec.maximum.astype(np.float32)


def run_episodes(envs: list, act: Act, on_step: OnStep | None = None,
                 max_steps: int | None = None) -> np.ndarray:
  """One episode in each of `envs` (reset here), in lockstep; returns each one's return of the
  reward the environments give."""
  low, high = action_bounds(envs[0])
  obs = np.stack([env.reset().observation for env in envs])
  returns = np.zeros(len(envs))
  running = np.ones(len(envs), bool)
  steps = 0
  while running.any() and (max_steps is None or steps < max_steps):
    action = np.clip(act(obs), low, high).astype(np.float32)
    for i in np.flatnonzero(running):
      before = obs[i].copy() if on_step is not None else None
      timestep = envs[i].step(action[i])
      returns[i] += timestep.reward
      obs[i] = timestep.observation
      running[i] = not timestep.last()
      if on_step is not None:
        on_step(i, before, action[i], timestep)
    steps += 1
  return returns


def run_batch_episodes(batch, act: Act, with_forward: bool = False):
  """One episode in each environment of `batch` (rlff.envs.EnvironmentBatch, reset here), in
  lockstep; returns each one's return. The returns of `run_episodes` on the same
  environments, computed on the batch's path (the batched physics where the task has one);
  an environment whose episode has ended is stepped on (the batch resets it) but not counted.
  With `with_forward`, (returns, each episode's summed forward reward term: NaN on a task
  that has none)."""
  low, high = action_bounds(batch)
  obs = batch.reset()
  returns, forward = np.zeros(len(batch)), np.zeros(len(batch))
  running = np.ones(len(batch), bool)
  while running.any():
    step = batch.step(np.clip(act(obs), low, high).astype(np.float32))
    returns[running] += step.reward[running]
    forward[running] += step.forward_reward[running]
    running &= ~step.last
    obs = step.observation
  return (returns, forward) if with_forward else returns
