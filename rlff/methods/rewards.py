"""One reward function per method: r'(s, a) from the environment reward and log D(s, a).

Each function reads like its equation (the paper's Eq. 4 for rlff) and returns r' with the batch
mean of each term, logged under `reward/*`. Positional inputs are what the learner provides
([T, B] arrays): `env_reward` (scaled by the learner, or raw with `ppo.scale_after_shaping`),
`log_d` = log(D(s, a) + eps) with label 1 = current policy, the critic's `value`/`next_value`
(in the units of `env_reward`) with the rollout's `discount`/`last`, and PPO's `gamma` and
`gae_lambda`. Keyword-only parameters are `config.shaping` fields, declared in
rlff/methods/registry.py; the registry refuses a function with any other parameter.
"""

import numpy as np

from rlff.agent import ppo


def sigmoid(x: np.ndarray) -> np.ndarray:
  return 0.5 * (1.0 + np.tanh(0.5 * x))  # Stable for any x.


def ppo_reward(env_reward):
  """r'(s, a) = r."""
  return env_reward, {}


def rlff_reward(env_reward, log_d, value, next_value, discount, last, gamma, gae_lambda, *,
                lambda1: float, use_discriminator: bool, use_advantage: bool):
  """r'(s, a) = r + lambda1 log D(s, a) + sigmoid(A(s, a))                       (paper, Eq. 4)

  A is the GAE advantage of the current critic on the rewards without the sigmoid term,
  r + lambda1 log D, not normalized. The switches drop a term (ablations).
  """
  disc_bonus = lambda1 * log_d if use_discriminator else np.zeros_like(env_reward)
  reward = env_reward + disc_bonus
  advantage_bonus = np.zeros_like(env_reward)
  if use_advantage:
    advantage, _ = ppo.gae(reward, value, next_value, discount, last, gamma, gae_lambda)
    advantage_bonus = sigmoid(advantage)
  return (reward + advantage_bonus).astype(np.float32), {
      "reward/disc_bonus": float(disc_bonus.mean()),
      "reward/advantage_bonus": float(advantage_bonus.mean())}


def pofd_reward(env_reward, log_d, *, lambda1: float):
  """r'(s, a) = r - lambda1 log D(s, a)        (Kang et al. 2018; D = 0 on expert pairs)."""
  disc_bonus = -lambda1 * log_d
  return (env_reward + disc_bonus).astype(np.float32), {"reward/disc_bonus": float(disc_bonus.mean())}


def gail_reward(env_reward, log_d, *, env_reward_coef: float):
  """r'(s, a) = coef r - log D(s, a)            (Ho & Ermon 2016; coef = 0: pure imitation)."""
  disc_bonus = -log_d
  return (env_reward_coef * env_reward + disc_bonus).astype(np.float32), {
      "reward/disc_bonus": float(disc_bonus.mean())}
