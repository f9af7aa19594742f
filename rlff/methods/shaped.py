"""A method as the learner is handed it: an object that relabels a rollout's reward with r'.

For methods with reference data it owns the discriminator, trains it on each rollout (label 1)
against the reference set (label 0), and gives the reward function log D (and logit D) on the
rollout; D sees the executed action (clipped to the bounds, as every reference action is),
never the raw Gaussian sample. With failures relative to the run
(rlff/failures/relative.py) D is trained on the run's recent samples instead, the rest
(label 1) against the failed (label 0), and judged on the new rollout before it joins them.

For methods with an `aux_reward` it owns their auxiliary critic V_aux, gives the reward
function V_aux(s) and V_aux(s'), then fits V_aux to the returns of `aux_reward`.
"""

import time

import numpy as np
import torch

from rlff.agent import ppo
from rlff.agent.gae import gae
from rlff.agent.learner import RewardInputs
from rlff.methods.aux_critic import AuxCritic
from rlff.methods.discriminator import DiscriminatorTrainer, log_d_of
from rlff.failures.own_episodes import OwnFailures
from rlff.methods.registry import Method, inputs_of, parameters_of
from rlff.failures.relative import RelativeFailures

LOG_D_QUANTILES = (10, 50, 90)  # Logged as disc/log_d_p10, ... on the policy's samples.


def reward_scale(moments: ppo.RunningMoments, rewarded: bool) -> float:
  """s_r, the env reward's running RMS per step, in whose units the centred terms are; 1 while
  the run has been given no reward at all. Under a sparse reward that may be a long while (a
  walker that falls before the first reward is delivered), and an RMS of nearly 0 (the moments'
  prior over a stream of zeros) would leave the failure term below the critic's noise exactly
  when only it can say anything."""
  return float(np.sqrt(moments.mean**2 + moments.var)) if rewarded else 1.0


class ShapedReward:
  """rlff.agent.learner.RewardRelabeller for one registered method."""

  def __init__(self, method: Method, shaping: dict,
               discriminator: DiscriminatorTrainer | None = None,
               reference: tuple[torch.Tensor, torch.Tensor] | None = None,
               aux_critic: AuxCritic | None = None, source: OwnFailures | None = None,
               relative: RelativeFailures | None = None, part=None):
    if (discriminator is None) != (method.reference is None) or (
        discriminator is None) != (reference is None and relative is None and source is None):
      raise ValueError(f"{method.name}: a method with reference data needs a discriminator and "
                       "the data (or failures relative to the run); one without needs neither")
    if (aux_critic is None) != (method.aux_reward is None):
      raise ValueError(f"{method.name}: an aux_reward needs an auxiliary critic, and only it")
    if (part is None) != (method.part is None):
      raise ValueError(f"{method.name}: a declared part is built with the method, and only it")
    self.method = method
    self.env_reward = method.env_reward
    self.parameters = {name: shaping[name] for name in method.parameters}
    self.discriminator = discriminator
    self.reference = reference  # (observations, actions) tensors, raw observations.
    self.aux_critic = aux_critic
    # A set the run fills as it goes, whose `reference()` replaces `reference`: its own failed
    # episodes (rlff/failures/own_episodes.py) or its best (rlff/methods/top_episodes.py).
    self.source = source
    self.relative = relative  # Or both of D's classes come from the run's recent episodes.
    self.part = part  # A replay, a heap, a reward model (rlff.methods.method.Part).
    # V_aux where the reward reads it: not with the method's gate off (rlff without its
    # advantage term), where evaluating and fitting it would feed nothing.
    self.uses_aux = aux_critic is not None and (
        method.aux_gate is None or bool(shaping[method.aux_gate]))
    needed = set(inputs_of(method.reward)) | set(inputs_of(method.aux_reward or method.reward))
    self.needs_logits = "logit_d" in needed
    self.env_reward_moments = ppo.RunningMoments()  # For the env reward's running RMS.
    self.rewarded = False  # Whether any env reward has been nonzero yet.

  def _call(self, function, available: dict):
    return function(*(available[name] for name in inputs_of(function)),
                    **{name: self.parameters[name] for name in parameters_of(function)})

  def relabel(self, inputs: RewardInputs) -> tuple[np.ndarray, dict]:
    rollout = inputs.rollout
    start = time.perf_counter()
    (log_d, log_d_next, logit_d), metrics = self._discriminate(inputs)
    metrics["perf/disc_seconds"] = time.perf_counter() - start
    if self.source is not None:  # After D's update: D never meets this rollout as both.
      metrics.update(self.source.add(rollout.observation, rollout.executed_action,
                                     rollout.reward, rollout.discount, rollout.last))
      self.reference = self.source.reference()
    if self.relative is not None:  # After D is judged on it, as above.
      self.relative.add(rollout.observation, rollout.executed_action, rollout.reward,
                        rollout.discount, rollout.last)
    self.env_reward_moments.add(inputs.env_reward)
    self.rewarded = self.rewarded or bool(np.any(inputs.env_reward))
    m = self.env_reward_moments
    available = {"env_reward": inputs.env_reward, "log_d": log_d, "log_d_next": log_d_next,
                 "logit_d": logit_d, "value": inputs.value, "next_value": inputs.next_value,
                 "discount": rollout.discount, "last": rollout.last, "gamma": inputs.gamma,
                 "gae_lambda": inputs.gae_lambda,
                 "env_reward_scale": reward_scale(m, self.rewarded)}
    if self.aux_critic is not None and not self.uses_aux:
      available["aux_value"] = available["aux_next_value"] = np.zeros(rollout.reward.shape)
    if self.uses_aux:
      flat = lambda x: inputs.normalize(torch.from_numpy(x).reshape(-1, x.shape[-1]))
      with torch.no_grad():
        norm_obs, norm_next = flat(rollout.observation), flat(rollout.next_observation)
      shape = rollout.reward.shape
      available["aux_value"] = self.aux_critic.values(norm_obs).reshape(shape)
      available["aux_next_value"] = self.aux_critic.values(norm_next).reshape(shape)
    start = time.perf_counter()
    if self.part is not None:
      available.update(self.part.provide(inputs))
    reward, terms = self._call(self.method.reward, available)
    if self.part is not None:  # It fits on the finished episodes after use, as PPO's critic.
      terms.update(self.part.observe(inputs))
    terms["perf/part_seconds"] = time.perf_counter() - start
    start = time.perf_counter()
    if self.uses_aux:  # Fitted after use, as PPO fits its critic.
      _, targets = gae(self._call(self.method.aux_reward, available),
                       available["aux_value"], available["aux_next_value"],
                       rollout.discount, rollout.last, inputs.gamma, inputs.gae_lambda)
      terms["loss/aux_value"] = self.aux_critic.fit(norm_obs, targets.reshape(-1))
    terms["perf/aux_seconds"] = time.perf_counter() - start
    return reward, {**terms, **metrics}

  def _discriminate(self, inputs: RewardInputs):
    """Updates D on this rollout against the reference set (or on the run's recent samples,
    the rest against the failed); returns log D on the rollout's (s, a), for a state-only D log D
    on its s' (the potential-based failure term), and logit D where the reward reads it."""
    if self.discriminator is None:
      return (None, None, None), {}
    obs, rollout = inputs.observation, inputs.rollout
    if self.reference is None and self.relative is None:  # A run's own set, still empty.
      zeros = np.zeros(rollout.reward.shape)
      return (zeros, None, zeros), {}
    with torch.no_grad():
      policy_obs = inputs.normalize(obs.reshape(-1, obs.shape[-1]))
    policy_act = torch.from_numpy(rollout.executed_action).reshape(policy_obs.shape[0], -1)
    trained, metrics = self._train_discriminator(inputs, policy_obs, policy_act)
    trainer = self.discriminator
    as_array = lambda x: x.reshape(rollout.reward.shape).numpy().astype(np.float64)
    logits = trainer.logits(policy_obs, policy_act)  # One pass for log D and logit D.
    log_d = as_array(log_d_of(logits))
    log_d_next = logit_d = None
    if trainer.discriminator.state_only:
      with torch.no_grad():
        next_obs = inputs.normalize(torch.from_numpy(rollout.next_observation).reshape(
            policy_obs.shape))
      log_d_next = as_array(log_d_of(trainer.logits(next_obs, None)))
    if self.needs_logits:  # Before any labels, D knows nothing: its term is 0.
      logit_d = as_array(logits) if trained else np.zeros_like(log_d)
    for q, value in zip(LOG_D_QUANTILES, np.percentile(log_d, LOG_D_QUANTILES)):
      metrics[f"disc/log_d_p{q}"] = float(value)
    return (log_d, log_d_next, logit_d), metrics

  def _train_discriminator(self, inputs: RewardInputs, policy_obs, policy_act):
    """(whether D was trained, its metrics): on the rollout against the reference set, or, with
    failures relative to the run, on the window's rest against its failed (as many of the rest
    as a rollout holds), once the window has labels."""
    trainer = self.discriminator
    if self.relative is None:  # The rollout is new to D; the reference set is not.
      with torch.no_grad():
        ref_obs = inputs.normalize(self.reference[0])
      return True, {**trainer.heldout_accuracy(policy=(policy_obs, policy_act)),
                    **trainer.update(policy_obs, policy_act, ref_obs, self.reference[1])}
    classes, metrics = self.relative.classes(policy_obs.shape[0])
    if classes is None:
      return False, metrics
    rest_obs, rest_act, failed_obs, failed_act, unseen = classes
    with torch.no_grad():
      rest_obs, failed_obs = inputs.normalize(rest_obs), inputs.normalize(failed_obs)
      (new_rest, new_rest_act), (new_failed, new_failed_act) = unseen
      unseen = ((inputs.normalize(new_rest), new_rest_act),
                (inputs.normalize(new_failed), new_failed_act))
    return True, {**metrics, **trainer.heldout_accuracy(*unseen),
                  **trainer.update(rest_obs, rest_act, failed_obs, failed_act)}

  def after_update(self, agent, optimizer, max_grad_norm: float) -> dict:
    """The part's own loss on the agent, after PPO's epochs, where the method adds one."""
    if self.part is None or not self.method.adds_loss:
      return {}
    return self.part.after_update(agent, optimizer, max_grad_norm)

  def save(self) -> dict:
    return {"discriminator": self.discriminator.save() if self.discriminator else None,
            "aux_critic": self.aux_critic.save() if self.aux_critic else None,
            "own_failures": self.source.save() if self.source else None,
            "part": self.part.save() if self.part else None,
            "relative": self.relative.save() if self.relative else None,
            "env_reward_moments": self.env_reward_moments.save(), "rewarded": self.rewarded}

  def restore(self, state: dict) -> None:
    if self.discriminator is not None:
      self.discriminator.restore(state["discriminator"])
    if self.aux_critic is not None:
      self.aux_critic.restore(state["aux_critic"])
    if self.source is not None:
      self.source.restore(state["own_failures"])
      self.reference = self.source.reference()
    if self.part is not None:
      self.part.restore(state["part"])
    if self.relative is not None:
      self.relative.restore(state["relative"])
    if "env_reward_moments" in state:  # Checkpoints before 2026-12-16 lack it (unread there).
      self.env_reward_moments.restore(state["env_reward_moments"])
    # Checkpoints before 2026-12-22 always used the RMS.
    self.rewarded = bool(state.get("rewarded", True))

