"""Deterministic evaluation on the dense reward: the paper's metric for every method."""

import numpy as np

from rlff.envs import make_environment


class Evaluator:
  """One dense-reward environment per evaluation seed, built once and reseeded before each
  evaluation, so every evaluation of a run starts from the same states."""

  def __init__(self, task: str, seeds: list[int]):
    self.seeds = list(seeds)
    self.envs = [make_environment(task, seed, alpha=1) for seed in self.seeds]

  def __call__(self, agent) -> list[float]:
    """Dense returns of one episode per seed, acting with the policy mean (all in lockstep)."""
    policy = agent.numpy_policy()
    policy.load(agent.policy_variables())
    spec = self.envs[0].action_spec()
    for env, seed in zip(self.envs, self.seeds):
      env.reseed(seed)
    obs = np.stack([env.reset().observation for env in self.envs])
    returns = np.zeros(len(self.envs))
    running = np.ones(len(self.envs), bool)
    while running.any():
      action = np.clip(policy.mean(obs), spec.minimum, spec.maximum)
      for i in np.flatnonzero(running):
        timestep = self.envs[i].step(action[i])
        returns[i] += timestep.reward
        obs[i] = timestep.observation
        running[i] = not timestep.last()
    return returns.tolist()
