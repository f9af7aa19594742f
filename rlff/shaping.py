"""One reward function per method: r'(s, a) from the environment reward and log D(s, a).

Each function reads like its equation (the paper's Eq. 4 for rlff) and returns r'
with the batch mean of each term, logged under `reward/*`. Inputs are [T, B] arrays: `env_reward`
(scaled by the learner, or raw with `ppo.scale_after_shaping`), `log_d` = log(D(s, a) + eps)
with label 1 = current policy, and the critic's `value`/`next_value` (in the units of
`env_reward`) with the rollout's `discount`/`last` for the GAE in Eq. 4.
"""

import dataclasses
from typing import Callable

import numpy as np

from rlff import ppo


def sigmoid(x: np.ndarray) -> np.ndarray:
  return 0.5 * (1.0 + np.tanh(0.5 * x))  # Stable for any x.


def ppo_reward(env_reward, **unused):
  """r'(s, a) = r."""
  del unused
  return env_reward, {}


def rlff_reward(env_reward, log_d, value, next_value, discount, last, gamma, gae_lambda,
                lambda1: float, use_discriminator: bool = True, use_advantage: bool = True,
                **unused):
  """r'(s, a) = r + lambda1 log D(s, a) + sigmoid(A(s, a))                       (paper, Eq. 4)

  A is the GAE advantage of the current critic on the rewards without the sigmoid term,
  r + lambda1 log D, not normalized. The switches drop a term (ablations).
  """
  del unused
  disc_bonus = lambda1 * log_d if use_discriminator else np.zeros_like(env_reward)
  reward = env_reward + disc_bonus
  advantage_bonus = np.zeros_like(env_reward)
  if use_advantage:
    advantage, _ = ppo.gae(reward, value, next_value, discount, last, gamma, gae_lambda)
    advantage_bonus = sigmoid(advantage)
  return (reward + advantage_bonus).astype(np.float32), {
      "reward/disc_bonus": float(disc_bonus.mean()),
      "reward/advantage_bonus": float(advantage_bonus.mean())}


def pofd_reward(env_reward, log_d, lambda1: float, **unused):
  """r'(s, a) = r - lambda1 log D(s, a)        (Kang et al. 2018; D = 0 on expert pairs)."""
  del unused
  disc_bonus = -lambda1 * log_d
  return (env_reward + disc_bonus).astype(np.float32), {"reward/disc_bonus": float(disc_bonus.mean())}


def gail_reward(env_reward, log_d, env_reward_coef: float, **unused):
  """r'(s, a) = coef r - log D(s, a)            (Ho & Ermon 2016; coef = 0: pure imitation)."""
  del unused
  disc_bonus = -log_d
  return (env_reward_coef * env_reward + disc_bonus).astype(np.float32), {
      "reward/disc_bonus": float(disc_bonus.mean())}


@dataclasses.dataclass(frozen=True)
class Method:
  reward_fn: Callable
  reference: str | None    # "failures", "demos" or None: what the discriminator is trained against.
  dense_env_reward: bool   # GAIL trains on the dense reward; the others on the sparse one.
  entropy_coef: float = 0.0  # PPO's entropy bonus unless the config sets one.


METHODS = {
    "ppo": Method(ppo_reward, None, False),
    # The paper's objective (Eq. 3, 5) keeps -H(pi) against the discriminator term, which
    # otherwise rewards a policy for looking unlike random actions, i.e. for shrinking its std.
    "rlff": Method(rlff_reward, "failures", False, entropy_coef=0.01),
    "pofd": Method(pofd_reward, "demos", False),
    "gail": Method(gail_reward, "demos", True),
}
