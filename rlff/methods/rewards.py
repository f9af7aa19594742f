"""One reward function per method: r'(s, a) from the environment reward and log D(s, a).

Each function reads like its equation (the paper's Eq. 4 for rlff) and returns r' with the batch
mean of each term, logged under `reward/*`. Positional inputs are what the learner provides
([T, B] arrays): `env_reward` (scaled by the learner, or raw with `ppo.scale_after_shaping`),
`log_d` = log(D(s, a) + eps) on the executed action with label 1 = current policy, the main
critic's `value`/`next_value` and the method's auxiliary critic's `aux_value`/`aux_next_value`
(both in the units of `env_reward`) with the rollout's `discount`/`last`, and PPO's `gamma` and
`gae_lambda`. Keyword-only parameters are `config.shaping` fields, declared in
rlff/methods/registry.py; the registry refuses a function with any other parameter.

Units: every shaping term is added raw to the environment reward as the learner gives it, which
is the reward divided by the running std of the return (`ppo.scale_rewards`); the logged
`reward/*_scale_ratio` says how large each term is next to the environment term.
"""

import numpy as np

from rlff.agent import ppo


def sigmoid(x: np.ndarray) -> np.ndarray:
  return 0.5 * (1.0 + np.tanh(0.5 * x))  # Stable for any x.


def scale_ratio(term, env_reward) -> float:
  """How large a shaping term is next to the environment term: the ratio of their root mean
  squares over the batch (inf where the environment gave nothing)."""
  env = float(np.sqrt(np.mean(np.square(env_reward))))
  term = float(np.sqrt(np.mean(np.square(term))))
  return term / env if env > 0 else float("inf") if term > 0 else 0.0


def ppo_reward(env_reward):
  """r'(s, a) = r."""
  return env_reward, {}


def rlff_base_reward(env_reward, log_d, *, lambda1: float, use_discriminator: bool):
  """r + lambda1 log D(s, a): rlff's reward without the sigmoid term, the reward whose advantage
  the sigmoid term reads (and the one rlff's auxiliary critic is trained on)."""
  return env_reward + (lambda1 * log_d if use_discriminator else 0.0)


def rlff_reward(env_reward, log_d, value, next_value, aux_value, aux_next_value, discount, last,
                gamma, gae_lambda, *, lambda1: float, use_discriminator: bool,
                use_advantage: bool, advantage: str, normalize_advantage: bool):
  """r'(s, a) = r + lambda1 log D(s, a) + sigmoid(A(s, a))                       (paper, Eq. 4)

  A is the advantage of the current policy on the reward without the sigmoid term,
  r + lambda1 log D: GAE over the auxiliary critic V_aux, trained on the returns of that reward
  (`advantage="aux_critic"`). `"shared_critic"` uses the main critic instead, as rlff first did:
  its targets include the sigmoid terms, so every TD error is short by their mean and A is
  biased low, the more so the earlier a step sits in the unroll. A is not normalized unless
  `normalize_advantage` (per batch). The switches drop a term (ablations).
  """
  base = rlff_base_reward(env_reward, log_d, lambda1=lambda1, use_discriminator=use_discriminator)
  advantage_bonus = np.zeros_like(env_reward)
  if use_advantage:
    v, next_v = (aux_value, aux_next_value) if advantage == "aux_critic" else (value, next_value)
    a, _ = ppo.gae(base, v, next_v, discount, last, gamma, gae_lambda)
    if normalize_advantage:
      a = (a - a.mean()) / (a.std() + 1e-8)
    advantage_bonus = sigmoid(a)
  return (base + advantage_bonus).astype(np.float32), {
      "reward/disc_bonus": float((lambda1 * log_d).mean()) if use_discriminator else 0.0,
      "reward/advantage_bonus": float(advantage_bonus.mean()),
      "reward/disc_bonus_scale_ratio": scale_ratio(base - env_reward, env_reward),
      "reward/advantage_bonus_scale_ratio": scale_ratio(advantage_bonus, env_reward),
      **advantage_diagnostics(advantage_bonus)}


def advantage_diagnostics(advantage_bonus: np.ndarray) -> dict:
  """The sigmoid term's spread, and its mean over the first and last tenth of the unroll: equal
  for an unbiased advantage, apart for one biased by where GAE is cut."""
  tenth = max(1, advantage_bonus.shape[0] // 10)
  return {"reward/advantage_bonus_std": float(advantage_bonus.std()),
          "reward/advantage_bonus_first_tenth": float(advantage_bonus[:tenth].mean()),
          "reward/advantage_bonus_last_tenth": float(advantage_bonus[-tenth:].mean())}


def bonus_reward(env_reward, *, bonus: float):
  """r'(s, a) = r + c: a constant per step, the control that tells rlff's sigmoid term as a mere
  bonus (an alive bonus where episodes can end early) from its advantage content."""
  return (env_reward + bonus).astype(np.float32), {
      "reward/constant_bonus": float(bonus),
      "reward/constant_bonus_scale_ratio": scale_ratio(np.full_like(env_reward, bonus), env_reward)}


def pofd_reward(env_reward, log_d, *, lambda1: float):
  """r'(s, a) = r - lambda1 log D(s, a)        (Kang et al. 2018; D = 0 on expert pairs)."""
  disc_bonus = -lambda1 * log_d
  return (env_reward + disc_bonus).astype(np.float32), {
      "reward/disc_bonus": float(disc_bonus.mean()),
      "reward/disc_bonus_scale_ratio": scale_ratio(disc_bonus, env_reward)}


def gail_reward(env_reward, log_d, *, env_reward_coef: float):
  """r'(s, a) = coef r - log D(s, a)            (Ho & Ermon 2016; coef = 0: pure imitation)."""
  disc_bonus = -log_d
  return (env_reward_coef * env_reward + disc_bonus).astype(np.float32), {
      "reward/disc_bonus": float(disc_bonus.mean()),
      "reward/disc_bonus_scale_ratio": scale_ratio(disc_bonus, env_reward_coef * env_reward)}
