"""Randomized return decomposition (RRD, Ren et al. 2022): a reward model R_hat(s, a), fitted
on finished episodes so that its mean over K random steps of an episode matches the episode's
return divided by its length,

  L(R_hat) = E_tau [ ( (1/K) sum_{k=1..K} R_hat(s_{t_k}, a_{t_k}) - G(tau) / T(tau) )^2 ],
  t_1 .. t_K drawn uniformly from the episode's steps (with replacement),

a Monte-Carlo form of the return decomposition whose full-episode sum it bounds. PPO trains on
R_hat(s, a) (or on r + R_hat; `shaping.rrd_with_env_reward`, rlff.methods.rewards.rrd_reward).

As the other episodic methods here, it is fitted on finished episodes (a buffer of the most
recent) and applied to the current batch; before any episode has finished R_hat is 0. Returns
are in the units of the reward PPO sees (the learner's scaled env reward), so R_hat is too.
"""

import numpy as np
import torch

from rlff.agent import adam_step
from rlff.methods import step_model
from rlff.methods.finished import EpisodeTracker
from rlff.methods.step_model import StepModel


def loss(net, norm_obs, action, target) -> torch.Tensor:
  """E[(mean over an episode's K sampled steps of R_hat(s, a) - G / T)^2]; the steps come
  grouped by episode, K to a row of `target`'s length."""
  model_reward = step_model.of(net, norm_obs, action).reshape(target.shape[0], -1)
  return (model_reward.mean(dim=1) - target).square().mean()


class ReturnDecomposition:

  def __init__(self, obs_dim: int, act_dim: int, num_envs: int, fields: dict, seed: int,
               loss_step=adam_step.eager):
    self.capacity, self.samples = fields["rrd_episodes"], fields["rrd_samples"]
    self.updates, self.batch_episodes = fields["rrd_updates"], fields["rrd_batch_episodes"]
    self.model = StepModel(obs_dim, act_dim, (64, 64), fields["rrd_learning_rate"], seed,
                           loss_step)
    self._step = self.model.stepper(loss)
    self.tracker = EpisodeTracker(num_envs, ("observation", "action", "reward"))
    self.episodes = []  # Oldest first: observation, action, per-step return (G / T).

  def provide(self, inputs) -> dict:
    if not self.episodes:
      return {"model_reward": np.zeros(inputs.rollout.reward.shape)}
    return {"model_reward": self.model.on_batch(inputs)}

  def observe(self, inputs) -> dict:
    rollout = inputs.rollout
    for episode in self.tracker.add(rollout.last, observation=rollout.observation,
                                    action=rollout.executed_action, reward=inputs.env_reward):
      self.episodes.append({"observation": episode["observation"], "action": episode["action"],
                            "target": float(episode["reward"].mean())})
    self.episodes = self.episodes[-self.capacity:]
    if not self.episodes:
      return {"rrd/episodes": 0.0}
    return {"rrd/episodes": float(len(self.episodes)), "loss/rrd": self._fit(inputs.normalize)}

  def _fit(self, normalize) -> float:
    """`updates` steps of L, each on `batch_episodes` episodes of `samples` steps each."""
    rng, total = self.model.rng, 0.0
    for _ in range(self.updates):
      chosen = rng.integers(0, len(self.episodes), self.batch_episodes)
      steps = [rng.integers(0, self.episodes[i]["observation"].shape[0], self.samples)
               for i in chosen]
      obs = np.concatenate([self.episodes[i]["observation"][s] for i, s in zip(chosen, steps)])
      act = np.concatenate([self.episodes[i]["action"][s] for i, s in zip(chosen, steps)])
      target = torch.tensor([self.episodes[i]["target"] for i in chosen], dtype=torch.float32)
      with torch.no_grad():
        norm_obs = normalize(torch.from_numpy(obs))
      total += self._step(norm_obs, torch.from_numpy(act), target)
    return total / max(self.updates, 1)

  def save(self) -> dict:
    return {"model": self.model.save(), "tracker": self.tracker.save(),
            "episodes": [{"observation": torch.from_numpy(e["observation"]),
                          "action": torch.from_numpy(e["action"]), "target": e["target"]}
                         for e in self.episodes]}

  def restore(self, state: dict) -> None:
    self.model.restore(state["model"])
    self.tracker.restore(state["tracker"])
    self.episodes = [{"observation": e["observation"].numpy().copy(),
                      "action": e["action"].numpy().copy(), "target": float(e["target"])}
                     for e in state["episodes"]]
