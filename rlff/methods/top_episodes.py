"""The run's best episodes so far, by return: self-imitation's reference set (GASIL, Guo et al.
2018; Gangwani et al. 2019). D tells the policy's samples (label 1) from the steps of the top K
episodes (label 0), and the policy is rewarded toward them: the success-side twin of failures
relative to the run.

Episodes are ranked by the return the method sees (its sparse return; in `accumulate` mode equal
to the dense one), a later episode winning a tie, and enter when they finish
(rlff/methods/finished.py). The set has the interface of rlff/failures/own_episodes.py's buffer
(`add`, `reference`), so the discriminator's code is the same for both.
"""

import numpy as np
import torch

from rlff.methods.finished import EpisodeTracker


class TopEpisodes:

  def __init__(self, num_envs: int, top_k: int):
    self.top_k = top_k
    self.tracker = EpisodeTracker(num_envs, ("observation", "action", "reward"))
    self.episodes = []  # Best first: dicts of observation, action, return, order.
    self.seen = 0

  def add(self, observation, action, reward, discount, last) -> dict:
    """Takes one rollout's [T, B] steps; each episode that ends in it competes for the top K."""
    for episode in self.tracker.add(last, observation=observation, action=action,
                                    reward=reward):
      self.seen += 1
      self.episodes.append({"observation": episode["observation"], "action": episode["action"],
                            "return": float(episode["reward"].sum()), "order": self.seen})
    self.episodes = sorted(self.episodes, key=lambda e: (-e["return"], -e["order"]))[:self.top_k]
    returns = [e["return"] for e in self.episodes]
    return {"imitation/top_episodes": float(len(returns)),
            "imitation/top_return_min": min(returns) if returns else 0.0,
            "imitation/top_return_max": max(returns) if returns else 0.0}

  def reference(self):
    """(observations, actions) tensors of the top episodes' steps, raw observations; None while
    no episode has finished."""
    if not self.episodes:
      return None
    return (torch.from_numpy(np.concatenate([e["observation"] for e in self.episodes])),
            torch.from_numpy(np.concatenate([e["action"] for e in self.episodes])))

  def save(self) -> dict:
    pack = lambda e: {"observation": torch.from_numpy(e["observation"]),
                      "action": torch.from_numpy(e["action"]), "return": e["return"],
                      "order": e["order"]}
    return {"tracker": self.tracker.save(), "episodes": [pack(e) for e in self.episodes],
            "seen": self.seen}

  def restore(self, state: dict) -> None:
    self.tracker.restore(state["tracker"])
    self.episodes = [{"observation": e["observation"].numpy().copy(),
                      "action": e["action"].numpy().copy(), "return": float(e["return"]),
                      "order": int(e["order"])} for e in state["episodes"]]
    self.seen = int(state["seen"])
