"""Deterministic evaluation on the dense reward: the paper's metric for every method."""

from rlff.agent.episodes import policy_mean, run_episodes
from rlff.envs import make_environment

EVAL_SEED_OFFSET = 1_000_003  # Evaluation episodes never share a seed with training envs.


def eval_seeds(seed: int, episodes: int) -> list[int]:
  return [EVAL_SEED_OFFSET + seed * 1000 + i for i in range(episodes)]


class Evaluator:
  """One dense-reward environment per evaluation seed, built once and reseeded before each
  evaluation, so every evaluation of a run starts from the same states."""

  def __init__(self, task: str, seeds: list[int]):
    self.seeds = list(seeds)
    self.envs = [make_environment(task, seed, alpha=1) for seed in self.seeds]

  def __call__(self, agent) -> list[float]:
    """Dense returns of one episode per seed, acting with the policy mean (all in lockstep)."""
    for env, seed in zip(self.envs, self.seeds):
      env.reseed(seed)
    return run_episodes(self.envs, policy_mean(agent)).tolist()
