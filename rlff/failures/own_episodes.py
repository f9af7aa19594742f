"""Failures from the run itself (`failures.own_episodes=true`): the paper defines a failure
as any trajectory that does not reach the desired outcome, and the run's own episodes that fell
(terminated) or ended below a return threshold are such trajectories, made by a policy that is
close to the current one. So D must learn what separates the policy from where it failed,
not how random an action is (the paper's expert states with uniform actions are separated at
98-99% from the start; RESULTS).

The set is a first-in first-out buffer of (observation, executed action) pairs, as large as the
failure set it starts from (the configured generator's), whose pairs the run's failed episodes
replace, oldest first. An episode is judged when it ends, on the environment reward the method
sees (its sparse return: in `accumulate` mode equal to the dense one), so episodes that span
several rollouts are kept per environment until then. Everything is saved for exact resume.
"""

import numpy as np
import torch

# Logged each iteration: the buffer's share of the run's own pairs, own episodes added so far,
# and the share of the run's ended episodes that were failures.
METRICS = ("failures/own_share", "failures/own_episodes", "failures/own_episode_share")


class OwnFailures:

  def __init__(self, observations: np.ndarray, actions: np.ndarray, num_envs: int,
               threshold: float):
    self.observations = np.array(observations, np.float32)
    self.actions = np.array(actions, np.float32)
    self.threshold = float(threshold)
    self.head = 0           # The oldest pair, overwritten next.
    self.own = 0            # Pairs in the buffer from the run's own episodes.
    self.episodes_added = 0
    self.episodes_seen = 0
    self.partial = [self._empty() for _ in range(num_envs)]  # Episodes not yet ended.

  def _empty(self) -> dict:
    return {"observations": np.zeros((0, self.observations.shape[1]), np.float32),
            "actions": np.zeros((0, self.actions.shape[1]), np.float32), "return": 0.0}

  @property
  def capacity(self) -> int:
    return self.observations.shape[0]

  def reference(self) -> tuple[torch.Tensor, torch.Tensor]:
    """The failure set as it stands: (raw observations, actions)."""
    return torch.from_numpy(self.observations), torch.from_numpy(self.actions)

  def add(self, observation: np.ndarray, action: np.ndarray, reward: np.ndarray,
          discount: np.ndarray, last: np.ndarray) -> dict:
    """Takes one rollout's [T, B] steps; each episode that ends in it and failed enters."""
    for b, episode in enumerate(self.partial):
      start = 0
      for t in [*np.flatnonzero(last[:, b]), None]:
        stop = observation.shape[0] if t is None else t + 1
        episode["observations"] = np.concatenate([episode["observations"],
                                                  observation[start:stop, b]])
        episode["actions"] = np.concatenate([episode["actions"], action[start:stop, b]])
        episode["return"] += float(reward[start:stop, b].sum())
        if t is not None:
          self._judge(episode, fell=discount[t, b] == 0)
          episode = self.partial[b] = self._empty()
        start = stop
    return {"failures/own_share": self.own / self.capacity,
            "failures/own_episodes": float(self.episodes_added),
            "failures/own_episode_share": self.episodes_added / max(1, self.episodes_seen)}

  def _judge(self, episode: dict, fell: bool) -> None:
    self.episodes_seen += 1
    if not (fell or episode["return"] < self.threshold):
      return
    self.episodes_added += 1
    obs, act = episode["observations"][-self.capacity:], episode["actions"][-self.capacity:]
    index = (self.head + np.arange(obs.shape[0])) % self.capacity
    self.observations[index], self.actions[index] = obs, act
    self.own = min(self.capacity, self.own + obs.shape[0])
    self.head = int((self.head + obs.shape[0]) % self.capacity)

  def save(self) -> dict:
    return {"observations": torch.from_numpy(self.observations.copy()),
            "actions": torch.from_numpy(self.actions.copy()),
            "counters": [self.head, self.own, self.episodes_added, self.episodes_seen],
            "partial": [{"observations": torch.from_numpy(e["observations"].copy()),
                         "actions": torch.from_numpy(e["actions"].copy()),
                         "return": e["return"]} for e in self.partial]}

  def restore(self, state: dict) -> None:
    self.observations = state["observations"].numpy().copy()
    self.actions = state["actions"].numpy().copy()
    self.head, self.own, self.episodes_added, self.episodes_seen = (int(x) for x in
                                                                    state["counters"])
    self.partial = [{"observations": e["observations"].numpy().copy(),
                     "actions": e["actions"].numpy().copy(), "return": float(e["return"])}
                    for e in state["partial"]]
