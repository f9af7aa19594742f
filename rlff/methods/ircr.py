"""Iterative relative credit refinement (IRCR, Gangwani, Zhou and Peng 2020): a step's guidance
reward is the return of the episode it belongs to, min-max normalised over the episodes kept,
a buffer of the most recent and a heap of the best:

  r_g(s_t, a_t) = (G(tau) - min G) / (max G - min G),  tau the episode holding (s_t, a_t),

the min and max taken over the recent buffer and the best heap together; PPO trains on r_g
alone (the method's reward, rlff.methods.rewards.ircr_reward).

Under PPO the steps of an episode still running are updated before its return is known. So,
as relative failures do, the credit is fitted on finished episodes and applied to the current
batch: a step model g(s, a) (rlff/methods/step_model.py) is fitted by squared error to the
normalised return of each kept step's episode, and the guidance of the batch's steps is
g(s, a), clipped to [0, 1]; before any episode has finished it is 0. Where IRCR's off-policy
learner reads each stored step's exact credit, the model smooths it over similar steps: the
same credit for a step of an episode that finished, an estimate of it for one that has not.
"""

import numpy as np
import torch

from rlff.agent import adam_step
from rlff.methods import step_model
from rlff.methods.finished import EpisodeTracker
from rlff.methods.step_model import StepModel


def loss(net, norm_obs, action, credit) -> torch.Tensor:
  """E[(f(s, a) - credit)^2] on a minibatch of steps, each with its episode's credit."""
  return (step_model.of(net, norm_obs, action) - credit).square().mean()


class IrcrCredit:

  def __init__(self, obs_dim: int, act_dim: int, num_envs: int, fields: dict, seed: int,
               loss_step=adam_step.eager):
    self.recent, self.best = fields["ircr_recent_episodes"], fields["ircr_best_episodes"]
    self.updates, self.batch_size = fields["ircr_updates"], fields["ircr_batch_size"]
    self.model = StepModel(obs_dim, act_dim, (64, 64), fields["ircr_learning_rate"], seed,
                           loss_step)
    self._step = self.model.stepper(loss)
    self.tracker = EpisodeTracker(num_envs, ("observation", "action", "reward"))
    self.kept = {"recent": [], "best": []}  # Episodes: observation, action, return, order.
    self.seen = 0

  def provide(self, inputs) -> dict:
    if not self.kept["recent"]:
      return {"guidance_reward": np.zeros(inputs.rollout.reward.shape)}
    return {"guidance_reward": np.clip(self.model.on_batch(inputs), 0.0, 1.0)}

  def observe(self, inputs) -> dict:
    """The finished episodes join the buffer and compete for the heap; the model is fitted."""
    rollout = inputs.rollout
    for episode in self.tracker.add(rollout.last, observation=rollout.observation,
                                    action=rollout.executed_action, reward=rollout.reward):
      self.seen += 1
      kept = {"observation": episode["observation"], "action": episode["action"],
              "return": float(episode["reward"].sum()), "order": self.seen}
      self.kept["recent"] = [*self.kept["recent"], kept][-self.recent:]
      best = sorted([*self.kept["best"], kept], key=lambda e: (-e["return"], -e["order"]))
      self.kept["best"] = best[:self.best]
    episodes = self._episodes()
    if not episodes:
      return {"ircr/episodes": 0.0}
    returns = np.array([e["return"] for e in episodes])
    metrics = {"ircr/episodes": float(len(episodes)), "ircr/return_min": float(returns.min()),
               "ircr/return_max": float(returns.max())}
    metrics["loss/ircr"] = self._fit(episodes, returns, inputs.normalize)
    return metrics

  def _episodes(self) -> list[dict]:
    """The buffer and the heap, each episode once."""
    orders = {e["order"] for e in self.kept["recent"]}
    return self.kept["recent"] + [e for e in self.kept["best"] if e["order"] not in orders]

  def _fit(self, episodes, returns, normalize) -> float:
    span = returns.max() - returns.min()
    credit = (returns - returns.min()) / span if span > 0 else np.zeros(returns.shape)
    obs = normalize(torch.from_numpy(np.concatenate([e["observation"] for e in episodes])))
    act = torch.from_numpy(np.concatenate([e["action"] for e in episodes]))
    target = torch.from_numpy(np.concatenate(
        [np.full(e["observation"].shape[0], c, np.float32) for e, c in zip(episodes, credit)]))
    total = 0.0
    for _ in range(self.updates):
      rows = torch.randint(0, target.shape[0], (self.batch_size,), generator=self.model.generator)
      total += self._step(obs[rows], act[rows], target[rows])
    return total / max(self.updates, 1)

  def save(self) -> dict:
    pack = lambda e: {"observation": torch.from_numpy(e["observation"]),
                      "action": torch.from_numpy(e["action"]), "return": e["return"],
                      "order": e["order"]}
    return {"model": self.model.save(), "tracker": self.tracker.save(), "seen": self.seen,
            "kept": {k: [pack(e) for e in v] for k, v in self.kept.items()}}

  def restore(self, state: dict) -> None:
    self.model.restore(state["model"])
    self.tracker.restore(state["tracker"])
    self.seen = int(state["seen"])
    unpack = lambda e: {"observation": e["observation"].numpy().copy(),
                        "action": e["action"].numpy().copy(), "return": float(e["return"]),
                        "order": int(e["order"])}
    self.kept = {k: [unpack(e) for e in v] for k, v in state["kept"].items()}
