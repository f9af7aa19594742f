"""The learner: owns the agent, its optimizer and the reward scaling; turns a rollout into an
update. It knows no method: it is handed one as a `RewardRelabeller`, which turns the
environment reward into the reward PPO optimizes (Acme's AIL: composition, not branches), so
actors never see a discriminator.

One iteration, top to bottom (`Learner.step`):
  1. V(s) and V(s') for the rollout with the current critic,
  2. the environment reward the method asks for (sparse or dense), scaled by the running std
     of the return (or, with `scale_after_shaping`, the shaped reward r' after step 3),
  3. the method's relabelling: r' (its discriminator, if it has one, is updated here),
  4. GAE on r', bootstrapping through time limits,
  5. PPO epochs, then the method's own loss where it adds one (`after_update`: SIL's),
  6. the observation normalizer absorbs the rollout (after the update, so the update saw the
     same normalization the actors acted with).
"""

import dataclasses
import time
from collections.abc import Callable
from typing import Protocol

import numpy as np
import torch

from rlff.agent import ppo
from rlff.agent.gae import gae
from rlff.agent.networks import Agent
from rlff.agent.rollout import Rollout


@dataclasses.dataclass(frozen=True)
class RewardInputs:
  """What a relabeller may read. `env_reward`, `value` and `next_value` are [T, B] arrays in
  one unit (the scaled reward's, or the raw reward's with `scale_after_shaping`);
  `normalize` maps raw observations to the agent's normalized ones."""
  rollout: Rollout
  observation: torch.Tensor  # The rollout's observations as a tensor, [T, B, obs_dim].
  env_reward: np.ndarray
  value: np.ndarray
  next_value: np.ndarray
  normalize: Callable[[torch.Tensor], torch.Tensor]
  gamma: float
  gae_lambda: float


class RewardRelabeller(Protocol):
  """A method, as the learner sees it (rlff.methods builds one per run)."""

  env_reward: str  # "sparse" or "dense": which environment reward it is defined on.

  def relabel(self, inputs: RewardInputs) -> tuple[np.ndarray, dict]:
    """(r' [T, B], metrics of its terms)."""

  def after_update(self, agent, optimizer: torch.optim.Optimizer, max_grad_norm: float) -> dict:
    """A method's own loss on the agent, stepped after PPO's epochs with its optimizer and
    clip (self-imitation learning's); {} for a method that only relabels."""

  def save(self) -> dict:
    ...

  def restore(self, state: dict) -> None:
    ...


class Learner:

  def __init__(self, agent: Agent, ppo_config, num_envs: int, total_iterations: int,
               relabeller: RewardRelabeller, seed: int, minibatch_step=ppo.autograd_step):
    self.agent = agent
    self.config = ppo_config
    self.relabeller = relabeller
    self.total_iterations = total_iterations
    self.optimizer = torch.optim.Adam(agent.parameters(), lr=ppo_config.learning_rate, eps=1e-5,
                                      fused=True)
    self.reward_scaler = (ppo.ReturnScaler(num_envs, ppo_config.gamma)
                          if ppo_config.scale_rewards else None)
    self.generator = torch.Generator().manual_seed(seed)
    self.iteration = 0
    self.minibatch_step = minibatch_step  # Each minibatch one `ppo.autograd_step` or its like.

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

    env_reward = rollout.dense_reward if self.relabeller.env_reward == "dense" else rollout.reward
    scale_before = self.reward_scaler is not None and not c.scale_after_shaping
    if scale_before:
      env_reward = self.reward_scaler(env_reward, rollout.last)
    # The critic is in the units of the rewards PPO sees; shaping sees values in its own units.
    units = self.reward_scaler.scale if self.reward_scaler and c.scale_after_shaping else 1.0
    relabel_start = time.perf_counter()
    reward, reward_metrics = self.relabeller.relabel(RewardInputs(
        rollout=rollout, observation=obs, env_reward=env_reward, value=value * units,
        next_value=next_value * units, normalize=self.agent.normalizer, gamma=c.gamma,
        gae_lambda=c.gae_lambda))
    relabel_seconds = time.perf_counter() - relabel_start
    if self.reward_scaler is not None and not scale_before:
      reward = self.reward_scaler(reward, rollout.last)
    advantage, returns = gae(reward, value, next_value, rollout.discount, rollout.last,
                             c.gamma, c.gae_lambda)

    for group in self.optimizer.param_groups:
      group["lr"] = self._learning_rate()
    flat = lambda x: torch.from_numpy(np.ascontiguousarray(x)).reshape(rollout.num_steps,
                                                                       *x.shape[2:])
    batch = {"observation": flat(rollout.observation), "action": flat(rollout.action),
             "log_prob": flat(rollout.log_prob), "advantage": flat(advantage.astype(np.float32)),
             "return": flat(returns.astype(np.float32))}
    update_start = time.perf_counter()
    metrics = ppo.update(self.agent, self.optimizer, batch, epochs=c.epochs,
                         num_minibatches=c.num_minibatches, clip_eps=c.clip_eps,
                         value_coef=c.value_coef, entropy_coef=c.entropy_coef,
                         max_grad_norm=c.max_grad_norm, generator=self.generator,
                         step=self.minibatch_step)
    method_start = time.perf_counter()
    metrics.update(self.relabeller.after_update(self.agent, self.optimizer, c.max_grad_norm))
    metrics["perf/method_loss_seconds"] = time.perf_counter() - method_start
    metrics["perf/update_seconds"] = method_start - update_start
    self.agent.normalizer.update(obs)
    self.iteration += 1

    metrics.update(reward_metrics)
    metrics["reward/env"] = float(env_reward.mean())
    metrics["ppo/explained_variance"] = ppo.explained_variance(value, returns)
    metrics["ppo/learning_rate"] = self.optimizer.param_groups[0]["lr"]
    metrics["perf/relabel_seconds"] = relabel_seconds  # The method's part of an iteration.
    metrics["perf/learner_seconds"] = time.perf_counter() - start
    return metrics

  def save(self) -> dict:
    return {"agent": self.agent.state_dict(), "optimizer": self.optimizer.state_dict(),
            "reward_scaler": self.reward_scaler.save() if self.reward_scaler else None,
            "generator": self.generator.get_state(), "iteration": self.iteration,
            "relabeller": self.relabeller.save()}

  def restore(self, state: dict) -> None:
    self.agent.load_state_dict(state["agent"])
    self.optimizer.load_state_dict(state["optimizer"])
    if self.reward_scaler is not None:
      self.reward_scaler.restore(state["reward_scaler"])
    self.generator.set_state(state["generator"])
    self.iteration = int(state["iteration"])
    self.relabeller.restore(state["relabeller"])
