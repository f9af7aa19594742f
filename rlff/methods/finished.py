"""Episodes as they finish, for the methods that learn from whole episodes (sil, self-imitation,
ircr, rrd): under PPO an episode may still be running when its steps are updated, so each of
these fits on the episodes that have finished and applies what it learned to the current batch,
as relative failures do (rlff/failures/relative.py).

`EpisodeTracker.add` takes a rollout's [T, B] arrays and returns every episode that ended in it,
whole (its steps from earlier rollouts joined on); the running ones are kept per environment,
and saved, so a resumed run finishes them as the uninterrupted one does.
"""

import numpy as np
import torch


class EpisodeTracker:

  def __init__(self, num_envs: int, fields: tuple[str, ...]):
    self.fields = fields
    self.partial = [self._empty() for _ in range(num_envs)]

  def _empty(self) -> dict:
    return {name: [] for name in self.fields}

  def add(self, last: np.ndarray, **arrays: np.ndarray) -> list[dict]:
    """Each episode that ends in this rollout (`last` [T, B]), as a dict of its steps' arrays
    under `fields`, in the order they ended (environments in order within a step)."""
    finished = []
    length = last.shape[0]
    for b in range(last.shape[1]):
      start = 0
      for t in [*np.flatnonzero(last[:, b]), None]:
        stop = length if t is None else t + 1
        if stop > start:
          for name in self.fields:
            # A copy: the runtime overwrites its rollout buffer with the next collect.
            self.partial[b][name].append(np.array(arrays[name][start:stop, b]))
        if t is not None:
          finished.append((t, b, {name: np.concatenate(parts)
                                  for name, parts in self.partial[b].items()}))
          self.partial[b] = self._empty()
        start = stop
    return [episode for _, _, episode in sorted(finished, key=lambda e: e[:2])]

  def save(self) -> dict:
    return {"partial": [{name: [torch.from_numpy(np.ascontiguousarray(p)) for p in parts]
                         for name, parts in episode.items()} for episode in self.partial]}

  def restore(self, state: dict) -> None:
    self.partial = [{name: [p.numpy().copy() for p in parts] for name, parts in episode.items()}
                    for episode in state["partial"]]


def discounted_returns(rewards: np.ndarray, gamma: float, bootstrap: float) -> np.ndarray:
  """R_t = r_t + gamma R_{t+1} over one episode of T steps, with R_T = `bootstrap`: d V(s_T),
  V(s_T) where the time limit cut it (d = 1), 0 where it terminated (d = 0)."""
  returns = np.empty(rewards.shape[0], np.float64)
  running = bootstrap
  for t in range(rewards.shape[0] - 1, -1, -1):
    running = rewards[t] + gamma * running
    returns[t] = running
  return returns
