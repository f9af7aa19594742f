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

from rlff.agent.gae import gae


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


def failure_shaping(log_d, log_d_next, logit_d, discount, gamma, env_reward_scale, *,
                    lambda1: float, failure_term: str):
  """rlff's term from D (label 1 = policy, 0 = failures), in one of three forms:

    additive:   lambda1 log D(s, a)                                            (paper, Eq. 4)
    potential:  F = gamma d Phi(s') - Phi(s),  Phi(s) = lambda1 log D(s)    (Ng et al. 1999)
    centred:    lambda1 s_r (f(s, a) - mean over the batch of f),  f = logit D

  The paper's term is <= 0 at every step, so where episodes end early it charges for every
  step survived and pays for ending them. The potential form's sum over an episode telescopes
  to gamma^T d_T Phi(s_T) - Phi(s_0) (d = 0 at a termination, whose absorbing state has
  potential 0): it leaves the optimal policy unchanged and cannot pay for surviving, only steer
  along the way. It is also no way to use failures: under GAE, F over a critic V is exactly a
  change of baseline to V + Phi, which a critic fitted to the shaped return absorbs
  (tests/methods/test_rewards.py), so it cannot move the policy whatever D knows.

  The centred form changes the objective and pays for nothing by itself: its batch mean is 0,
  so neither surviving nor ending an episode earns anything, and what it pays a step for is
  looking unlike the failures relative to the rest of the batch. s_r is the environment
  reward's running RMS per step, so lambda1 is in the task's own units.
  """
  if failure_term == "centred":
    return lambda1 * env_reward_scale * (logit_d - logit_d.mean())
  if failure_term == "potential":
    return lambda1 * (gamma * discount * log_d_next - log_d)
  return lambda1 * log_d


def rlff_base_reward(env_reward, log_d, log_d_next, logit_d, discount, gamma, env_reward_scale,
                     *, lambda1: float, use_discriminator: bool, failure_term: str):
  """r + the failure term: rlff's reward without its advantage term, the reward whose advantage
  that term reads (and the one rlff's auxiliary critic is trained on)."""
  return env_reward + _failure_bonus((log_d, log_d_next, logit_d), discount, gamma,
                                     env_reward_scale, lambda1, use_discriminator, failure_term)


def _failure_bonus(d_outputs, discount, gamma, env_reward_scale, lambda1, use_discriminator,
                   failure_term):
  """The failure term from D's outputs (log D, log D at s', logit D), or 0 with the
  discriminator term switched off (the ablation)."""
  if not use_discriminator:
    return 0.0
  log_d, log_d_next, logit_d = d_outputs
  return failure_shaping(log_d, log_d_next, logit_d, discount, gamma, env_reward_scale,
                         lambda1=lambda1, failure_term=failure_term)


def advantage_term(a, env_reward_scale, *, advantage_form: str, beta: float,
                   normalize_advantage: bool):
  """The paper's sigmoid(A) (A normalized per batch with `normalize_advantage`), or

    centred:  beta s_r (sigmoid(A / sigma_A) - 1/2)

  with s_r the env reward's running RMS per step and sigma_A A's std over the batch. The
  paper's term is 0.50 +- 0.07 a step, an alive bonus in the scaled reward's units whatever A
  says; the centred one is odd in A (no bonus for merely being there) and sized against the
  task's own reward, so one beta fits every task.
  """
  if advantage_form == "centred":
    return beta * env_reward_scale * (sigmoid(a / (a.std() + 1e-8)) - 0.5)
  if normalize_advantage:
    a = (a - a.mean()) / (a.std() + 1e-8)
  return sigmoid(a)


def rlff_reward(env_reward, log_d, log_d_next, logit_d, value, next_value, aux_value,
                aux_next_value, discount, last, gamma, gae_lambda, env_reward_scale, *,
                lambda1: float,
                use_discriminator: bool, use_advantage: bool, advantage: str,
                normalize_advantage: bool, advantage_form: str, beta: float, failure_term: str):
  """r'(s, a) = r + lambda1 log D(s, a) + sigmoid(A(s, a))                       (paper, Eq. 4)

  A is the advantage of the current policy on the reward without the sigmoid term,
  r + lambda1 log D: GAE over the auxiliary critic V_aux, trained on the returns of that reward
  (`advantage="aux_critic"`). `"shared_critic"` uses the main critic instead, as rlff first did:
  its targets include the sigmoid terms, so every TD error is short by their mean and A is
  biased low, the more so the earlier a step sits in the unroll. The switches drop a term
  (ablations); `failure_term` and `advantage_form` pick the forms of its two terms (above).
  """
  disc_bonus = _failure_bonus((log_d, log_d_next, logit_d), discount, gamma, env_reward_scale,
                              lambda1, use_discriminator, failure_term)
  base = env_reward + disc_bonus  # rlff_base_reward, the reward V_aux learns.
  advantage_bonus = np.zeros_like(env_reward)
  if use_advantage:
    v, next_v = (aux_value, aux_next_value) if advantage == "aux_critic" else (value, next_value)
    a, _ = gae(base, v, next_v, discount, last, gamma, gae_lambda)
    advantage_bonus = advantage_term(a, env_reward_scale, advantage_form=advantage_form,
                                     beta=beta, normalize_advantage=normalize_advantage)
  return (base + advantage_bonus).astype(np.float32), {
      "reward/disc_bonus": float(np.mean(disc_bonus)),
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


def self_imitation_reward(env_reward, log_d, logit_d, env_reward_scale, *, lambda1: float,
                          imitation_form: str):
  """Toward the run's best episodes (D: label 1 = policy, 0 = the top K episodes), in one of
  two forms:

    additive:  r - lambda1 log D(s, a)                                (GASIL, Guo et al. 2018)
    centred:   r - lambda1 s_r (f(s, a) - mean over the batch of f),  f = logit D

  The additive term is >= 0 at every step, so where falls end an episode it also pays for
  surviving; the centred one pays for nothing by itself (its batch mean is 0), only for
  looking like the best episodes relative to the rest of the batch, in the task's own units.
  """
  if imitation_form == "centred":
    bonus = -lambda1 * env_reward_scale * (logit_d - logit_d.mean())
  else:
    bonus = -lambda1 * log_d
  return (env_reward + bonus).astype(np.float32), {
      "reward/disc_bonus": float(bonus.mean()),
      "reward/disc_bonus_scale_ratio": scale_ratio(bonus, env_reward)}


def ircr_reward(guidance_reward):
  """r'(s, a) = r_g(s, a): the normalised return of the step's episode, fitted on finished
  episodes and applied to this batch (rlff/methods/ircr.py; Gangwani, Zhou and Peng 2020)."""
  return guidance_reward.astype(np.float32), {"reward/guidance": float(guidance_reward.mean())}


def rrd_reward(env_reward, model_reward, *, rrd_with_env_reward: bool):
  """r'(s, a) = R_hat(s, a), or r + R_hat(s, a) with `rrd_with_env_reward`: the learned
  decomposition of the episode's return (rlff/methods/rrd.py; Ren et al. 2022)."""
  reward = env_reward + model_reward if rrd_with_env_reward else model_reward
  return reward.astype(np.float32), {"reward/model": float(model_reward.mean())}
