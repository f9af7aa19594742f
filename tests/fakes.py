"""A tiny dm_env environment with known rewards, for wrapper properties."""

import dm_env
import numpy as np
from dm_env import specs


class FakeEnvironment(dm_env.Environment):
  """Episodes of `length` steps with random rewards; `terminate_at` ends one early (discount 0)."""

  def __init__(self, length: int, seed: int = 0, terminate_at: int | None = None):
    self.length, self.terminate_at = length, terminate_at
    self.rng = np.random.default_rng(seed)
    self.t = 0

  def reset(self):
    self.t = 0
    return dm_env.restart(self._obs())

  def step(self, action):
    del action
    self.t += 1
    reward = float(self.rng.uniform(0, 1))
    if self.terminate_at is not None and self.t == self.terminate_at:
      return dm_env.termination(reward, self._obs())
    if self.t >= self.length:
      return dm_env.truncation(reward, self._obs())
    return dm_env.transition(reward, self._obs())

  def _obs(self):
    return {"b": np.full((2, 2), self.t, np.float64), "a": np.float64(-self.t)}

  def observation_spec(self):
    return {"b": specs.Array((2, 2), np.float64), "a": specs.Array((), np.float64)}

  def action_spec(self):
    return specs.BoundedArray((1,), np.float32, -1.0, 1.0)

  def save(self):
    return {"t": self.t, "rng": self.rng.bit_generator.state}

  def restore(self, state):
    self.t = state["t"]
    self.rng.bit_generator.state = state["rng"]
