"""The fixed-length batch of experience an actor returns: arrays shaped [T, B, ...].

`action` is the policy's raw Gaussian sample (its log-probability is `log_prob`); `executed_action`
is that sample clipped to the action bounds, the action the environment applied. `reward` is the
environment reward the agent is given (sparse for alpha > 1); `dense_reward` is kept only for
logging and for methods defined on the dense reward (GAIL). `discount` is the environment's: 0 where
an episode terminated, 1 where it was truncated by the time limit, so value targets bootstrap from
V(next_observation) on truncation. `last` marks episode ends."""

import dataclasses

import numpy as np

FIELDS = {  # name -> (trailing shape key, dtype)
    "observation": ("obs", np.float32),
    "next_observation": ("obs", np.float32),
    "action": ("act", np.float32),
    "executed_action": ("act", np.float32),
    "log_prob": (None, np.float32),
    "reward": (None, np.float32),
    "dense_reward": (None, np.float32),
    "discount": (None, np.float32),
    "last": (None, np.float32),
}


def field_shapes(unroll_length: int, num_envs: int, obs_dim: int, act_dim: int) -> dict:
  trailing = {"obs": (obs_dim,), "act": (act_dim,), None: ()}
  return {name: ((unroll_length, num_envs) + trailing[key], dtype)
          for name, (key, dtype) in FIELDS.items()}


@dataclasses.dataclass
class Rollout:
  observation: np.ndarray
  next_observation: np.ndarray
  action: np.ndarray
  executed_action: np.ndarray
  log_prob: np.ndarray
  reward: np.ndarray
  dense_reward: np.ndarray
  discount: np.ndarray
  last: np.ndarray
  # Episodes that ended inside this rollout: dicts with dense_return, sparse_return, length.
  episodes: list = dataclasses.field(default_factory=list)

  @classmethod
  def zeros(cls, unroll_length: int, num_envs: int, obs_dim: int, act_dim: int) -> "Rollout":
    shapes = field_shapes(unroll_length, num_envs, obs_dim, act_dim)
    return cls(**{name: np.zeros(shape, dtype) for name, (shape, dtype) in shapes.items()})

  def env_slice(self, start: int, stop: int) -> "Rollout":
    """A view of environments [start, stop): actors write their share in place."""
    return Rollout(**{name: getattr(self, name)[:, start:stop] for name in FIELDS})

  @property
  def num_steps(self) -> int:
    return self.reward.size

  def copy(self) -> "Rollout":
    """A rollout of its own: the runtime's buffer is overwritten by its next collect."""
    return Rollout(**{name: getattr(self, name).copy() for name in FIELDS},
                   episodes=[dict(e) for e in self.episodes])

  def state(self) -> dict:
    """Its arrays and episodes, for a checkpoint (`Rollout(**state)` rebuilds it)."""
    return {**{name: getattr(self, name) for name in FIELDS}, "episodes": self.episodes}
