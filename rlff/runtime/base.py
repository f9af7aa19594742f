"""The runtime interface and the description of the actors it runs."""

import abc
import dataclasses
import time
from collections.abc import Callable

import numpy as np
from absl import logging

from rlff.agent.rollout import Rollout


@dataclasses.dataclass(frozen=True)
class ActorPlan:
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


class Patience:
  """How long a worker runtime waits for an actor's answer before it counts the actor as hung
  (alive but not answering: a stuck simulator, a frozen or swapped-out process, a node that
  stopped answering), ends it for good and restarts it as if it had died.

  `timeout_s` > 0 is a fixed wait for every command. 0 (the default) measures: each command
  (collect, evaluate, ...) waits FACTOR times the longest that command has taken on any actor
  so far, never less than FLOOR_S; a command not measured yet, and an actor's start, wait
  UNMEASURED_S. A fixed wait below STARTUP_S does not apply to starting (imports take seconds)."""

  FLOOR_S, FACTOR, UNMEASURED_S, STARTUP_S = 60.0, 10.0, 600.0, 120.0

  def __init__(self, timeout_s: float = 0.0):
    self.timeout_s = float(timeout_s)
    self._longest = {}

  def seconds(self, command: str) -> float:
    if command == "start":
      return max(self.timeout_s, self.STARTUP_S) if self.timeout_s > 0 else self.UNMEASURED_S
    if self.timeout_s > 0:
      return self.timeout_s
    if command not in self._longest:
      return self.UNMEASURED_S
    return max(self.FLOOR_S, self.FACTOR * self._longest[command])

  def deadline(self, command: str) -> float:
    return time.monotonic() + self.seconds(command)

  def answered(self, command: str, seconds: float) -> None:
    self._longest[command] = max(self._longest.get(command, 0.0), seconds)


class Runtime(abc.ABC):
  """Publishes parameters to actors and gathers their rollouts."""

  def start(self, variables: np.ndarray) -> None:
    """Builds the actors if that waits for the parameter size (worker runtimes); idempotent."""
    del variables

  @abc.abstractmethod
  def collect(self, variables: np.ndarray) -> Rollout:
    """All actors act with `variables` for one unroll; the result is valid until the next call."""

  def begin_collect(self, variables: np.ndarray) -> None:
    """`collect` in two halves, so the learner can update while the actors step (policy lag
    1): this one starts the unroll and returns, `end_collect` waits for its rollout. Here the
    unroll runs inside `end_collect`; the worker runtimes overlap it. Nothing else may be
    asked of the runtime between the two."""
    self._begun = variables.copy()

  def end_collect(self) -> Rollout:
    variables, self._begun = self._begun, None
    return self.collect(variables)

  @abc.abstractmethod
  def evaluate(self, variables: np.ndarray, seeds: list[int]) -> list[dict]:
    """One deterministic dense-reward episode per seed, acting with `variables`, split among
    the actors (in seed order): each the actor's {"return", "forward"}; the actors' training
    state is left as it was."""

  @abc.abstractmethod
  def save(self) -> list:
    """Each actor's full state (environments mid-episode, RNG), for checkpoints."""

  @abc.abstractmethod
  def restore(self, states: list) -> None:
    ...

  def close(self) -> None:  # noqa: B027  (nothing to release unless a runtime holds workers)
    pass

  def __enter__(self):
    return self

  def __exit__(self, *exc):
    self.close()


class WorkerRuntime(Runtime):
  """What the worker runtimes (processes, ray) share: the restart budget, how long to wait for
  an answer (Patience), each actor's state as of the end of the last collect (what a restarted
  actor resumes from), and the guards on reading and setting those states."""

  def __init__(self, plan: ActorPlan, max_restarts: int, actor_timeout_s: float = 0.0):
    self.plan = plan
    self.restarts = RestartBudget(max_restarts)
    self.patience = Patience(actor_timeout_s)
    self._states = []
    self._in_flight = None  # What `_begin` sent and `_end` has not read yet.

  @abc.abstractmethod
  def _begin(self, variables: np.ndarray, command: str, arguments: list) -> None:
    """Every actor starts `command` with the parameters `variables` and its own argument."""

  @abc.abstractmethod
  def _end(self) -> list:
    """The actors' answers to the command begun, in order; a dead actor is restarted (from its
    state at the start of the iteration) and asked again."""

  def _round(self, variables: np.ndarray, command: str, arguments: list) -> list:
    self._begin(variables, command, arguments)
    return self._end()

  @abc.abstractmethod
  def begin_collect(self, variables: np.ndarray) -> None:
    """Sends the unroll to the workers and returns: they collect while the learner updates."""

  @abc.abstractmethod
  def end_collect(self) -> Rollout:
    ...

  def collect(self, variables: np.ndarray) -> Rollout:
    self.begin_collect(variables)
    return self.end_collect()

  @abc.abstractmethod
  def _started(self) -> bool:
    ...

  @abc.abstractmethod
  def _push_states(self, states: list) -> None:
    """Sets each live actor to its state."""

  def save(self) -> list:
    if not self._started():
      raise RuntimeError("runtime not started")
    return list(self._states)

  def restore(self, states: list) -> None:
    if not self._started():
      raise RuntimeError("runtime not started: call start(variables) first")
    if len(states) != len(self.plan.recipes):
      raise ValueError(f"{len(states)} actor states for {len(self.plan.recipes)} actors")
    self._push_states(states)
    self._states = list(states)


def split(items: list, parts: int) -> list[list]:
  """`items` in `parts` consecutive pieces whose sizes differ by at most one (first ones larger),
  as environments are split among actors."""
  sizes = [len(items) // parts + (i < len(items) % parts) for i in range(parts)]
  bounds = np.cumsum([0] + sizes)
  return [list(items[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]


def place(items: list, i: int, item) -> None:
  """items[i] = item, appending when i is the next index (an actor's first start)."""
  if i < len(items):
    items[i] = item
  else:
    items.append(item)
