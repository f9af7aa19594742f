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
    self.layout = observation_layout(environment.observation_spec())
    self._keys = [key for key, _ in self.layout]
    self._size = sum(size for _, size in self.layout)

  def _flatten(self, observation) -> np.ndarray:
    out = np.empty(self._size, np.float32)
    i = 0
    for key in self._keys:
      value = np.asarray(observation[key]).ravel()
      out[i:i + value.size] = value
      i += value.size
    return out

  def reset(self) -> dm_env.TimeStep:
    timestep = self.environment.reset()
    return timestep._replace(observation=self._flatten(timestep.observation))

  def step(self, action) -> dm_env.TimeStep:
    timestep = self.environment.step(action)
    return timestep._replace(observation=self._flatten(timestep.observation))

  def observation_spec(self):
    return specs.Array((self._size,), np.float32, name="observation")
