"""The runtime interface and the description of the actors it runs."""

import abc
import dataclasses
from typing import Callable

import numpy as np
from absl import logging

from rlff.rollout import Rollout


@dataclasses.dataclass(frozen=True)
class ActorLayout:
  """What to build and how rollouts are shaped. `recipes[i]()` builds actor i (picklable, so it
  can be built in another process); actor i owns `envs_per_actor[i]` consecutive environments."""
  recipes: tuple[Callable, ...]
  envs_per_actor: tuple[int, ...]
  unroll_length: int
  obs_dim: int
  act_dim: int

  @property
  def num_envs(self) -> int:
    return sum(self.envs_per_actor)

  def env_ranges(self) -> list[tuple[int, int]]:
    bounds = np.cumsum((0,) + tuple(self.envs_per_actor))
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


class ActorFailure(RuntimeError):
  """Actors died more often than the run allows. The runtime still holds every actor's state
  at the start of the failed iteration, so the run can checkpoint and stop cleanly."""


class RestartBudget:
  """How many times a run may restart a dead actor. A restarted actor resumes from its state at
  the start of the iteration and collects that iteration again with the same parameters, so
  the data of an iteration never mixes parameters, and a run that lost an actor samples
  exactly what it would have sampled without the failure."""

  def __init__(self, limit: int):
    self.limit, self.used = limit, 0

  def take(self, what: str) -> None:
    if self.used >= self.limit:
      raise ActorFailure(f"{what}; {self.limit} actor restart{'s' * (self.limit != 1)} allowed "
                         "per run (runtime.max_restarts), none left")
    self.used += 1
    logging.warning("%s; restarting it from its state at the start of this iteration "
                    "(restart %d of %d)", what, self.used, self.limit)


class Runtime(abc.ABC):
  """Publishes parameters to actors and gathers their rollouts."""

  def start(self, variables: np.ndarray) -> None:
    """Builds the actors if that waits for the parameter size (worker runtimes); idempotent."""
    del variables

  @abc.abstractmethod
  def collect(self, variables: np.ndarray) -> Rollout:
    """All actors act with `variables` for one unroll; the result is valid until the next call."""

  @abc.abstractmethod
  def get_actor_states(self) -> list:
    """Each actor's full state (environments mid-episode, RNG), for checkpoints."""

  @abc.abstractmethod
  def set_actor_states(self, states: list) -> None:
    ...

  def close(self) -> None:
    pass

  def __enter__(self):
    return self

  def __exit__(self, *exc):
    self.close()
