"""A method as the learner is handed it: an object that relabels a rollout's reward with r'.

For methods with reference data it owns the discriminator, trains it on each rollout (label 1)
against the reference set (label 0), and gives the reward function log D on the rollout.
"""

import numpy as np
import torch

from rlff.agent.learner import RewardInputs
from rlff.methods.discriminator import DiscriminatorTrainer
from rlff.methods.registry import Method


class ShapedReward:
  """rlff.agent.learner.RewardRelabeller for one registered method."""

  def __init__(self, method: Method, shaping: dict,
               discriminator: DiscriminatorTrainer | None = None,
               reference: tuple[torch.Tensor, torch.Tensor] | None = None):
    if (discriminator is None) != (method.reference is None) or (
        discriminator is None) != (reference is None):
      raise ValueError(f"{method.name}: a method with reference data needs a discriminator and "
                       "the data; one without needs neither")
    self.method = method
    self.env_reward = method.env_reward
    self.parameters = {name: shaping[name] for name in method.parameters}
    self.discriminator = discriminator
    self.reference = reference  # (observations, actions) tensors, raw observations.

  def relabel(self, inputs: RewardInputs) -> tuple[np.ndarray, dict]:
    log_d, metrics = self._discriminate(inputs)
    available = {"env_reward": inputs.env_reward, "log_d": log_d, "value": inputs.value,
                 "next_value": inputs.next_value, "discount": inputs.rollout.discount,
                 "last": inputs.rollout.last, "gamma": inputs.gamma,
                 "gae_lambda": inputs.gae_lambda}
    reward, terms = self.method.reward(*(available[name] for name in self.method.inputs),
                                       **self.parameters)
    return reward, {**terms, **metrics}

  def _discriminate(self, inputs: RewardInputs):
    """Updates D on this rollout against the reference set; returns log D on the rollout."""
    if self.discriminator is None:
      return None, {}
    obs, rollout = inputs.observation, inputs.rollout
    with torch.no_grad():
      policy_obs = inputs.normalize(obs.reshape(-1, obs.shape[-1]))
      ref_obs = inputs.normalize(self.reference[0])
    policy_act = torch.from_numpy(rollout.action).reshape(policy_obs.shape[0], -1)
    metrics = self.discriminator.update(policy_obs, policy_act, ref_obs, self.reference[1])
    with torch.no_grad():
      log_d = self.discriminator.discriminator.log_d(policy_obs, policy_act)
    return log_d.reshape(rollout.reward.shape).numpy().astype(np.float64), metrics

  def state_dict(self) -> dict:
    return {"discriminator": self.discriminator.state_dict() if self.discriminator else None}

  def load_state_dict(self, state: dict) -> None:
    if self.discriminator is not None:
      self.discriminator.load_state_dict(state["discriminator"])
