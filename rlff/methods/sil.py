"""Self-imitation learning (Oh et al. 2018, PPO+SIL): a replay of the run's past steps with
their discounted returns R, and an extra loss on top of PPO's that imitates the steps whose
return beat the critic's estimate:

  L_sil = w ( E[-log pi(a|s) (R - V(s))+]  +  beta_v E[1/2 ((R - V(s))+)^2] )

with (.)+ = max(., 0), the policy term's weight held fixed (no gradient through (R - V)+ into
the policy), w the loss weight and beta_v the value weight. Minibatches are drawn by priority
((R - V(s))+)^exponent, recomputed with the current critic before each iteration's SIL updates.

It adds a loss, not a reward: the learner takes it through `after_update`, the same hook for any
method (rlff.agent.learner), after PPO's epochs, with PPO's optimizer and gradient clip. R is in
the units of the reward PPO sees (the learner's scaled env reward), as V is; an episode cut by
the time limit is bootstrapped with V(s_T) at the time it ended.
"""

import functools

import numpy as np
import torch

from rlff.agent import adam_step
from rlff.methods.finished import EpisodeTracker, discounted_returns


def sil_loss(agent, norm_obs, action, returns, *, value_weight: float):
  """(policy term, value term) of L_sil on one minibatch, before the loss weight."""
  value = agent.value_normalized(norm_obs)
  clipped = torch.clamp(returns - value, min=0.0)
  policy_term = -(agent.log_prob_normalized(norm_obs, action) * clipped.detach()).mean()
  value_term = 0.5 * clipped.square().mean()
  return policy_term, value_weight * value_term


def positive_advantage(agent, observation, returns):
  """(R - V(s))+ over the replay's raw observations, with the current critic and normalizer:
  the priorities' base."""
  return torch.clamp(returns - agent.value_normalized(agent.normalizer(observation)), min=0.0)


def weighted_loss(agent, norm_obs, action, returns, *, value_weight: float, loss_weight: float):
  """(L_sil, (its policy term, its value term)): what the optimizer steps on."""
  policy_term, value_term = sil_loss(agent, norm_obs, action, returns, value_weight=value_weight)
  return loss_weight * (policy_term + value_term), (policy_term, value_term)


class SilReplay:
  """The method's part (rlff.methods.shaped): its replay, filled as episodes finish, and its
  updates of the agent, each a `loss_step` (rlff.agent.adam_step) on `weighted_loss`."""

  def __init__(self, obs_dim: int, act_dim: int, num_envs: int, fields: dict, seed: int,
               loss_step=adam_step.eager):
    self.updates, self.batch_size = fields["sil_updates"], fields["sil_batch_size"]
    self.capacity = fields["sil_buffer_steps"]
    self.value_weight, self.loss_weight = fields["sil_value_weight"], fields["sil_loss_weight"]
    self.exponent = fields["sil_priority_exponent"]
    self.tracker = EpisodeTracker(num_envs, ("observation", "action", "reward", "bootstrap"))
    self.observation = np.zeros((0, obs_dim), np.float32)
    self.action = np.zeros((0, act_dim), np.float32)
    self.returns = np.zeros(0, np.float32)
    self.generator = torch.Generator().manual_seed(int(seed) * 7919 + 17)
    self._loss_step, self._step = loss_step, None
    self._positive_advantage = loss_step.evaluate(positive_advantage)

  def provide(self, inputs) -> dict:
    return {}

  def observe(self, inputs) -> dict:
    """The episodes that ended in this rollout join the replay, oldest steps leaving first."""
    rollout = inputs.rollout
    bootstrap = rollout.discount * inputs.next_value  # d V(s'): read at an episode's end.
    done = self.tracker.add(rollout.last, observation=rollout.observation,
                            action=rollout.action, reward=inputs.env_reward, bootstrap=bootstrap)
    if done:  # One copy of the replay a rollout, however many episodes ended in it.
      self.observation = np.concatenate([self.observation, *(e["observation"] for e in done)])
      self.action = np.concatenate([self.action, *(e["action"] for e in done)])
      self.returns = np.concatenate([self.returns, *(
          discounted_returns(e["reward"], inputs.gamma, e["bootstrap"][-1]).astype(np.float32)
          for e in done)])
    keep = slice(max(0, self.returns.shape[0] - self.capacity), None)
    self.observation, self.action = self.observation[keep], self.action[keep]
    self.returns = self.returns[keep]
    return {"sil/buffer_steps": float(self.returns.shape[0])}

  def after_update(self, agent, optimizer, max_grad_norm: float) -> dict:
    """`updates` minibatches of L_sil, drawn by priority from the replay."""
    metrics = {"sil/positive_share": 0.0, "loss/sil_policy": 0.0, "loss/sil_value": 0.0}
    if self.returns.shape[0] == 0 or not self.updates:
      return metrics
    obs, returns = torch.from_numpy(self.observation), torch.from_numpy(self.returns)
    advantage = self._positive_advantage(agent, obs, returns)
    metrics["sil/positive_share"] = float((advantage > 0).float().mean())
    if not bool((advantage > 0).any()):
      return metrics
    priority = advantage.double() ** self.exponent
    action = torch.from_numpy(self.action)
    if self._step is None:  # PPO's clip, known from the first update on.
      self._step = self._loss_step(functools.partial(
          weighted_loss, value_weight=self.value_weight, loss_weight=self.loss_weight),
          max_grad_norm)
    for _ in range(self.updates):
      rows = torch.multinomial(priority, self.batch_size, replacement=True,
                               generator=self.generator)
      # The normalizer is elementwise: normalizing the drawn rows is normalizing them all.
      _, (policy_term, value_term) = self._step(agent, optimizer, agent.normalizer(obs[rows]),
                                                action[rows], returns[rows])
      metrics["loss/sil_policy"] += float(policy_term) / self.updates
      metrics["loss/sil_value"] += float(value_term) / self.updates
    return metrics

  def save(self) -> dict:
    return {"tracker": self.tracker.save(), "observation": torch.from_numpy(self.observation),
            "action": torch.from_numpy(self.action), "returns": torch.from_numpy(self.returns),
            "generator": self.generator.get_state()}

  def restore(self, state: dict) -> None:
    self.tracker.restore(state["tracker"])
    self.observation = state["observation"].numpy().copy()
    self.action = state["action"].numpy().copy()
    self.returns = state["returns"].numpy().copy()
    self.generator.set_state(state["generator"])
