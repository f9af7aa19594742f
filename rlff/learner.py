"""The learner: owns the agent, optimizer, reward scaling and discriminator; turns a rollout
into an update. Actors never see the discriminator: rewards are relabelled here.

One iteration, top to bottom (`Learner.step`):
  1. V(s) and V(s') for the rollout with the current critic,
  2. the environment reward (dense for methods defined on it), scaled by the running std of
     the return (or, with `scale_after_shaping`, the shaped reward r' after step 4),
  3. for methods with reference data: the discriminator's update on this rollout (label 1)
     against the reference set (label 0), then log D(s, a) on the rollout,
  4. the method's shaped reward r' (rlff.shaping),
  5. GAE on r', bootstrapping through time limits,
  6. PPO epochs,
  7. the observation normalizer absorbs the rollout (after the update, so the update saw the
     same normalization the actors acted with).
"""

import time

import numpy as np
import torch

from rlff import ppo
from rlff.discriminator import DiscriminatorTrainer
from rlff.networks import Agent
from rlff.shaping import Method
from rlff.rollout import Rollout


class Learner:

  def __init__(self, agent: Agent, ppo_config, num_envs: int, total_iterations: int,
               method: Method, seed: int, shaping_kwargs: dict | None = None,
               discriminator: DiscriminatorTrainer | None = None, reference=None):
    if not (discriminator is None) == (reference is None) == (method.reference is None):
      raise ValueError("a method with reference data needs a discriminator and the data")
    self.agent = agent
    self.config = ppo_config
    self.method = method
    self.shaping_kwargs = shaping_kwargs or {}
    self.discriminator = discriminator
    self.reference = reference  # (observations, actions) tensors, raw observations.
    self.total_iterations = total_iterations
    self.optimizer = torch.optim.Adam(agent.parameters(), lr=ppo_config.learning_rate, eps=1e-5,
                                      fused=True)
    self.reward_scaler = ppo.ReturnScaler(num_envs, ppo_config.gamma) if ppo_config.scale_rewards else None
    self.generator = torch.Generator().manual_seed(seed)
    self.iteration = 0

  def policy_variables(self) -> np.ndarray:
    return self.agent.policy_variables()

  def _learning_rate(self) -> float:
    if not self.config.anneal_lr:
      return self.config.learning_rate
    return self.config.learning_rate * (1.0 - self.iteration / self.total_iterations)

  def step(self, rollout: Rollout) -> dict:
    start = time.perf_counter()
    c = self.config
    obs = torch.from_numpy(rollout.observation)
    with torch.no_grad():
      value = self.agent.value_of(obs).numpy()
      next_value = self.agent.value_of(torch.from_numpy(rollout.next_observation)).numpy()

    env_reward = rollout.dense_reward if self.method.dense_env_reward else rollout.reward
    scale_before = self.reward_scaler is not None and not c.scale_after_shaping
    if scale_before:
      env_reward = self.reward_scaler(env_reward, rollout.last)
    # The critic is in the units of the rewards PPO sees; shaping sees values in its own units.
    units = self.reward_scaler.scale if self.reward_scaler and c.scale_after_shaping else 1.0
    log_d, disc_metrics = self._discriminate(obs, rollout)
    reward, reward_metrics = self.method.reward_fn(
        env_reward=env_reward, log_d=log_d, value=value * units, next_value=next_value * units,
        discount=rollout.discount, last=rollout.last, gamma=c.gamma, gae_lambda=c.gae_lambda,
        **self.shaping_kwargs)
    if self.reward_scaler is not None and not scale_before:
      reward = self.reward_scaler(reward, rollout.last)
    advantage, returns = ppo.gae(reward, value, next_value, rollout.discount, rollout.last,
                                 c.gamma, c.gae_lambda)

    for group in self.optimizer.param_groups:
      group["lr"] = self._learning_rate()
    flat = lambda x: torch.from_numpy(np.ascontiguousarray(x)).reshape(rollout.num_steps, *x.shape[2:])
    batch = {"observation": flat(rollout.observation), "action": flat(rollout.action),
             "log_prob": flat(rollout.log_prob), "advantage": flat(advantage.astype(np.float32)),
             "return": flat(returns.astype(np.float32))}
    metrics = ppo.update(self.agent, self.optimizer, batch, epochs=c.epochs,
                         num_minibatches=c.num_minibatches, clip_eps=c.clip_eps,
                         value_coef=c.value_coef, entropy_coef=c.entropy_coef,
                         max_grad_norm=c.max_grad_norm, generator=self.generator)
    self.agent.normalizer.update(obs)
    self.iteration += 1

    metrics.update(reward_metrics)
    metrics.update(disc_metrics)
    metrics["reward/env"] = float(env_reward.mean())
    metrics["ppo/explained_variance"] = ppo.explained_variance(value, returns)
    metrics["ppo/learning_rate"] = self.optimizer.param_groups[0]["lr"]
    metrics["perf/learner_seconds"] = time.perf_counter() - start
    return metrics

  def _discriminate(self, obs: torch.Tensor, rollout: Rollout):
    """Updates D on this rollout against the reference set; returns log D on the rollout."""
    if self.discriminator is None:
      return None, {}
    normalize = self.agent.normalizer
    with torch.no_grad():
      policy_obs = normalize(obs.reshape(-1, obs.shape[-1]))
      ref_obs = normalize(self.reference[0])
    policy_act = torch.from_numpy(rollout.action).reshape(policy_obs.shape[0], -1)
    metrics = self.discriminator.update(policy_obs, policy_act, ref_obs, self.reference[1])
    with torch.no_grad():
      log_d = self.discriminator.discriminator.log_d(policy_obs, policy_act)
    return log_d.reshape(rollout.reward.shape).numpy().astype(np.float64), metrics

  def state_dict(self) -> dict:
    return {"agent": self.agent.state_dict(), "optimizer": self.optimizer.state_dict(),
            "reward_scaler": self.reward_scaler.state_dict() if self.reward_scaler else None,
            "generator": self.generator.get_state(), "iteration": self.iteration,
            "discriminator": self.discriminator.state_dict() if self.discriminator else None}

  def load_state_dict(self, state: dict) -> None:
    self.agent.load_state_dict(state["agent"])
    self.optimizer.load_state_dict(state["optimizer"])
    if self.reward_scaler is not None:
      self.reward_scaler.load_state_dict(state["reward_scaler"])
    self.generator.set_state(state["generator"])
    self.iteration = int(state["iteration"])
    if self.discriminator is not None:
      self.discriminator.load_state_dict(state["discriminator"])
