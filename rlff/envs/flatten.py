"""One float32 observation vector, keys in the order of the task's observation spec.

The order is the suite's (an OrderedDict per task), recorded by `observation_layout` so that
demonstration files can say exactly what each column is.
"""

import dm_env
import numpy as np
from dm_env import specs

from rlff.envs.wrapper import EnvironmentWrapper


def observation_layout(observation_spec) -> list[tuple[str, int]]:
  """[(key, size), ...] in flatten order."""
  return [(key, int(np.prod(spec.shape, dtype=int))) for key, spec in observation_spec.items()]


class FlattenObservation(EnvironmentWrapper):
  """Concatenates the observation dict into one float32 vector."""

  def __init__(self, environment: dm_env.Environment):
    super().__init__(environment)
    spec = environment.observation_spec()
    self.layout = observation_layout(spec)
    self._size = sum(size for _, size in self.layout)
    # (key, where it goes, whether it needs ravel): values of rank <= 1 are assigned as they
    # are, which is the cheapest copy numpy offers (this runs on every environment step).
    self._slots, start = [], 0
    for key, size in self.layout:
      self._slots.append((key, slice(start, start + size), len(spec[key].shape) > 1))
      start += size

  def flatten(self, observation) -> np.ndarray:
    """The task's observation dict as this wrapper's flat float32 vector."""
    out = np.empty(self._size, np.float32)
    for key, where, ravel in self._slots:
      out[where] = np.ravel(observation[key]) if ravel else observation[key]
    return out

  def reset(self):
    timestep = self.environment.reset()
    return timestep._replace(observation=self.flatten(timestep.observation))

  def step(self, action):
    timestep = self.environment.step(action)
    return timestep._replace(observation=self.flatten(timestep.observation))

  def observation_spec(self):
    return specs.Array((self._size,), np.float32, name="observation")
