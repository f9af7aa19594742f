"""Failures relative to the run (`failures.relative=true`): among the run's recent episodes, the
worst fraction q by return, and where an episode ends by falling, its last N steps before the
fall, never more than its second half. The other class is the rest of the same recent samples.

Why half at most: early in a walker's training every episode falls within a few dozen steps, and
with N = 50 every step of the window was a fall's (the first tuning runs: a failed-step share
of 1 for a whole run), so D had no other class and the term was 0 while the policy most needed
it. A fall's second half against its first is then what D learns: the states that come before
a fall, against the ones an episode starts in.

Why relative: a rule with an absolute threshold ("returned below half the expert's") that
nearly every episode misses labels the policy itself as failed (85-100% of a run's late
episodes, RESULTS "Do failures help?"), and D then tells the policy from its own recent past.
Here both classes come from the same window of the same policy's episodes, so what D can learn
is what separates the run's worse episodes from its better ones, and the share labelled failed
is about q by construction. Ties in return (a sparse task's zero-return episodes) are broken at
random, so the share stays q there too.

`other_class="best"` (the contrast): D's other class is the steps of the window's best q
episodes by return (their fall tails stay failed) instead of all the rest, so D tells the run's
successes (label 1) from its failures (label 0), and the centred term on logit D rewards a step
for looking like the first relative to the batch. Label 1 is then not the current policy, as it
is everywhere else: both classes are the run's own, picked by return.

`labels="shuffled"` is the control: the same number of episodes and of fall tails, picked at
random from the window each iteration; what remains is D's noise and the term's shape.

Episodes enter the window when they end, judged on the reward the method sees (its sparse
return; in `accumulate` mode equal to the dense one); an episode is kept per environment until
it ends. Everything is saved for exact resume.
"""

import numpy as np
import torch

from rlff.failures.fields import LABELS, MIN_EPISODES

# Logged each iteration: episodes in the window, the share of them labelled failed, and the
# share of the window's steps in the failed class.
METRICS = ("failures/window_episodes", "failures/failed_episode_share",
           "failures/failed_step_share")


class RelativeFailures:

  def __init__(self, obs_dim: int, act_dim: int, num_envs: int, *, worst_share: float,
               fall_steps: int, window: int, labels: str, seed: int, other_class: str = "rest"):
    """The keyword arguments are config.failures' RELATIVE fields (rlff/failures/fields.py),
    passed by name."""
    if labels not in LABELS:
      raise ValueError(f"labels must be one of {LABELS}, got {labels!r}")
    self.obs_dim, self.act_dim = obs_dim, act_dim
    self.worst_share, self.fall_steps, self.window = worst_share, fall_steps, window
    self.labels, self.other_class = labels, other_class
    self.best = set()  # With other_class="best": the window's best episodes, by index.
    self.rng = np.random.default_rng([seed, 23])
    self.episodes = []  # The window, oldest first: dicts of observations, actions, return, fell.
    self.partial = [self._empty() for _ in range(num_envs)]
    self.newest = 0  # Episodes the last `add` brought in, which D has not trained on yet.

  def _empty(self) -> dict:
    return {"observations": np.zeros((0, self.obs_dim), np.float32),
            "actions": np.zeros((0, self.act_dim), np.float32), "return": 0.0, "fell": False}

  def add(self, observation, action, reward, discount, last) -> None:
    """Takes one rollout's [T, B] steps; each episode that ends in it enters the window."""
    self.newest = int(np.count_nonzero(last))
    for b in range(len(self.partial)):
      start = 0
      for t in [*np.flatnonzero(last[:, b]), None]:
        stop = observation.shape[0] if t is None else t + 1
        episode = self.partial[b]
        episode["observations"] = np.concatenate([episode["observations"],
                                                  observation[start:stop, b]])
        episode["actions"] = np.concatenate([episode["actions"], action[start:stop, b]])
        episode["return"] += float(reward[start:stop, b].sum())
        if t is not None:
          episode["fell"] = bool(discount[t, b] == 0)
          self.episodes = [*self.episodes, episode][-self.window:]
          self.partial[b] = self._empty()
        start = stop

  def _failed_masks(self) -> list[np.ndarray]:
    """Per episode of the window, which of its steps are in the failed class."""
    n = len(self.episodes)
    worst = int(round(self.worst_share * n))
    tails = [i for i, e in enumerate(self.episodes) if e["fell"]] if self.fall_steps else []
    if self.labels == "worst":
      returns = np.array([e["return"] for e in self.episodes])
      order = np.lexsort((self.rng.permutation(n), returns))  # By return, ties at random.
      failed = set(order[:worst].tolist())
      self.best = set(order[n - worst:].tolist()) - failed
    else:  # The same counts, picked at random.
      failed = set(self.rng.choice(n, worst, replace=False).tolist())
      tails = self.rng.choice(n, len(tails), replace=True).tolist()
      if self.other_class == "best":
        others = [i for i in range(n) if i not in failed]
        self.best = set(self.rng.choice(others, min(worst, len(others)), replace=False).tolist())
    masks = [np.full(e["observations"].shape[0], i in failed) for i, e in
             enumerate(self.episodes)]
    for i in tails:
      length = masks[i].shape[0]
      steps = min(self.fall_steps, length // 2)  # The first half stays on the other side.
      # A fall's last steps; in the control, as many at a random place of a random episode.
      stop = length if self.labels == "worst" else int(self.rng.integers(steps, length + 1))
      masks[i][stop - steps:stop] = True
    return masks

  def classes(self, samples: int):
    """(the rest: observations, actions; failed: observations, actions; unseen) as tensors of
    raw observations, `samples` of the rest drawn at random (D trains on as many as a rollout
    holds), and the metrics; (None, metrics) while the window is too short to label. `unseen`
    is ((observations, actions) of the rest, of the failed) among the steps of the episodes
    the last `add` brought in, which D meets here for the first time."""
    metrics = {"failures/window_episodes": float(len(self.episodes))}
    if len(self.episodes) < MIN_EPISODES:
      return None, metrics
    masks = self._failed_masks()
    failed = np.concatenate(masks)
    obs = np.concatenate([e["observations"] for e in self.episodes])
    act = np.concatenate([e["actions"] for e in self.episodes])
    metrics["failures/failed_episode_share"] = float(np.mean([m.all() for m in masks]))
    metrics["failures/failed_step_share"] = float(failed.mean())
    rest = np.flatnonzero(~failed)
    if self.other_class == "best":  # The best episodes' steps (their fall tails stay failed).
      best = np.concatenate([np.full(m.shape[0], i in self.best) for i, m in enumerate(masks)])
      rest = np.flatnonzero(best & ~failed)
    if rest.size == 0 or failed.all():
      return None, metrics
    first_new = sum(m.shape[0] for m in masks[:max(0, len(masks) - self.newest)])
    new_rest, new_failed = rest[rest >= first_new], np.flatnonzero(failed[first_new:]) + first_new
    rest = self.rng.choice(rest, min(samples, rest.size), replace=False)
    as_tensor = lambda x: torch.from_numpy(np.ascontiguousarray(x))
    unseen = tuple((as_tensor(obs[rows]), as_tensor(act[rows])) for rows in (new_rest, new_failed))
    return (as_tensor(obs[rest]), as_tensor(act[rest]), as_tensor(obs[failed]),
            as_tensor(act[failed]), unseen), metrics

  def save(self) -> dict:
    pack = lambda e: {"observations": torch.from_numpy(e["observations"].copy()),
                      "actions": torch.from_numpy(e["actions"].copy()),
                      "return": e["return"], "fell": e["fell"]}
    return {"episodes": [pack(e) for e in self.episodes],
            "partial": [pack(e) for e in self.partial],
            "rng": self.rng.bit_generator.state, "newest": self.newest}

  def restore(self, state: dict) -> None:
    unpack = lambda e: {"observations": e["observations"].numpy().copy(),
                        "actions": e["actions"].numpy().copy(), "return": float(e["return"]),
                        "fell": bool(e["fell"])}
    self.episodes = [unpack(e) for e in state["episodes"]]
    self.partial = [unpack(e) for e in state["partial"]]
    self.rng.bit_generator.state = state["rng"]
    self.newest = int(state.get("newest", 0))  # Checkpoints before it: no unseen episodes.
