"""Deterministic evaluation on the dense reward: the paper's metric for every method."""

import numpy as np
import torch

from rlff.envs import make_environment


def evaluate(agent, task: str, seeds: list[int]) -> list[float]:
  """Dense returns of one episode per seed, acting with the policy mean (all in lockstep)."""
  envs = [make_environment(task, seed, alpha=1) for seed in seeds]
  spec = envs[0].action_spec()
  obs = np.stack([env.reset().observation for env in envs])
  returns = np.zeros(len(envs))
  running = np.ones(len(envs), bool)
  while running.any():
    with torch.no_grad():
      action = agent.policy_mean(agent.normalizer(torch.from_numpy(obs))).numpy()
    action = np.clip(action, spec.minimum, spec.maximum)
    for i in np.flatnonzero(running):
      timestep = envs[i].step(action[i])
      returns[i] += timestep.reward
      obs[i] = timestep.observation
      running[i] = not timestep.last()
  for env in envs:
    env.close()
  return returns.tolist()
