"""The learner: owns the agent, optimizer and reward scaling; turns a rollout into an update.

One iteration, top to bottom (`Learner.step`):
  1. V(s) and V(s') for the rollout with the current critic,
  2. the environment reward, scaled by the running std of the return,
  3. the method's shaped reward r' (`reward_fn`, from rlff.shaping),
  4. GAE on r', bootstrapping through time limits,
  5. PPO epochs,
  6. the observation normalizer absorbs the rollout (after the update, so the update saw the
     same normalization the actors acted with).
"""

import time

import numpy as np
import torch

from rlff import ppo
from rlff.networks import Agent
from rlff.rollout import Rollout


class Learner:

  def __init__(self, agent: Agent, ppo_config, num_envs: int, total_iterations: int,
               reward_fn, seed: int):
    self.agent = agent
    self.config = ppo_config
    self.reward_fn = reward_fn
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

    env_reward = rollout.reward
    if self.reward_scaler is not None:
      env_reward = self.reward_scaler(env_reward, rollout.last)
    reward, reward_metrics = self.reward_fn(env_reward=env_reward, rollout=rollout, value=value,
                                            next_value=next_value)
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
    metrics["reward/env"] = float(rollout.reward.mean())
    metrics["ppo/explained_variance"] = ppo.explained_variance(value, returns)
    metrics["ppo/learning_rate"] = self.optimizer.param_groups[0]["lr"]
    metrics["perf/learner_seconds"] = time.perf_counter() - start
    return metrics

  def state_dict(self) -> dict:
    return {"agent": self.agent.state_dict(), "optimizer": self.optimizer.state_dict(),
            "reward_scaler": self.reward_scaler.state_dict() if self.reward_scaler else None,
            "generator": self.generator.get_state(), "iteration": self.iteration}

  def load_state_dict(self, state: dict) -> None:
    self.agent.load_state_dict(state["agent"])
    self.optimizer.load_state_dict(state["optimizer"])
    if self.reward_scaler is not None:
      self.reward_scaler.load_state_dict(state["reward_scaler"])
    self.generator.set_state(state["generator"])
    self.iteration = int(state["iteration"])
