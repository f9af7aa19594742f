"""One worker process per actor on this machine, sharing memory with the learner.

Parameters and rollouts never travel through pipes: the learner writes the flat parameter
vector into shared memory once per iteration and each worker writes its environments' slice of
the rollout in place. Pipes carry only commands and the small list of finished episodes.
What a worker does is rlff/runtime/worker.py; this module is the learner's side: starting,
asking, restarting and closing the workers.

Each worker returns its actor's state with every rollout. A worker that dies (killed, out of
memory) is started again from that state and collects the iteration again, within the run's
restart budget (rlff.runtime.base.RestartBudget); the other workers' slices are kept. A worker
that is alive but gives no answer in time (rlff.runtime.base.Patience: stopped, stuck, swapped
out) is ended with SIGKILL and restarted the same way.

Workers fork from a server that has imported what builds them (rlff.runtime.forkserver).
"""

import os
import signal
import time

import numpy as np
from absl import logging

from rlff.envs import PhysicsError
from rlff.agent.rollout import FIELDS, Rollout, field_shapes
from rlff.runtime import forkserver, worker
from rlff.runtime.base import ActorPlan, WorkerRuntime, place, split


class WorkerError(RuntimeError):
  """An actor process failed; carries its traceback."""


class _Died(Exception):
  """A worker's pipe closed: the process is gone."""


class _Hung(Exception):
  """A worker gave no answer before its deadline."""


class ProcessRuntime(WorkerRuntime):

  def __init__(self, plan: ActorPlan, max_restarts: int = 0, actor_timeout_s: float = 0.0):
    super().__init__(plan, max_restarts, actor_timeout_s)
    self._shapes = field_shapes(plan.unroll_length, plan.num_envs, plan.obs_dim,
                                plan.act_dim)
    self._shared = None
    self._procs, self._conns = [], []
    self._context = forkserver.context(plan.recipes, __name__)

  def _spawn(self, i: int):
    """Starts worker i (again); its "ready" message is the caller's to receive."""
    try:
      self._start_worker(i)
    except OSError as e:  # The server's socket: a TMPDIR too long for AF_UNIX, say.
      if self._context.get_start_method() == "spawn":
        raise
      logging.warning("the actors' forkserver could not start (%s); each actor starts in a "
                      "fresh interpreter instead", e)
      self._context = forkserver.fresh_interpreters()
      self._start_worker(i)

  def _start_worker(self, i: int):
    parent, child = self._context.Pipe()
    proc = self._context.Process(target=worker.serve, daemon=True,
                                 args=(child, self.plan.recipes[i], self._shared.shm.name,
                                       self._shared.shapes, self.plan.env_ranges()[i]))
    try:
      proc.start()
    except BaseException:
      parent.close()
      raise
    finally:
      child.close()
    place(self._procs, i, proc)
    place(self._conns, i, parent)

  def _start(self, num_variables: int):
    shapes = dict(self._shapes, variables=((num_variables,), np.float32))
    self._shared = worker.SharedArrays(shapes)
    for i in range(len(self.plan.recipes)):
      self._spawn(i)
    for i in range(len(self._conns)):
      try:
        self._receive(i, self.patience.deadline("start"))
      except _Died:
        self._restart(i, self._death(i))
      except _Hung:
        self._restart(i, self._end_hung(i, "start"))
    self._buffer = Rollout(**{k: self._shared.arrays[k] for k in FIELDS})
    self._states = [self._ask(i, "save") for i in range(len(self._conns))]

  def _receive(self, i: int, deadline: float | None = None):
    """Worker i's answer; _Hung if it has none by `deadline` (time.monotonic())."""
    try:
      if deadline is not None and not self._conns[i].poll(max(0.0, deadline - time.monotonic())):
        raise _Hung()
      status, value = self._conns[i].recv()
    except (EOFError, OSError) as e:
      raise _Died() from e
    if status == "diverged":
      raise PhysicsError(f"actor {i}: {value}")
    if status == "error":
      raise WorkerError(f"actor {i} failed:\n{value}")
    return value

  def _send(self, i: int, message) -> None:
    try:
      self._conns[i].send(message)
    except (BrokenPipeError, ConnectionResetError, OSError) as e:
      raise _Died() from e

  def _ask(self, i: int, command, argument=None):
    try:
      self._send(i, (command, argument))
      return self._receive(i, self.patience.deadline(command))
    except _Died:
      raise WorkerError(f"actor {i} died (exit code {self._exit_code(i)})") from None
    except _Hung:
      raise WorkerError(self._end_hung(i, command)) from None

  def _exit_code(self, i: int):
    self._procs[i].join(timeout=5)
    return self._procs[i].exitcode

  def _death(self, i: int) -> str:
    return f"actor {i} (pid {self._procs[i].pid}) died with exit code {self._exit_code(i)}"

  def _end_hung(self, i: int, command: str) -> str:
    """Ends hung worker i for good (SIGKILL reaches a stopped process too); what happened."""
    pid = self._procs[i].pid
    try:
      os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
      pass
    self._procs[i].join(timeout=10)
    return (f"actor {i} (pid {pid}) gave no answer to {command} within "
            f"{self.patience.seconds(command):.0f} s (runtime.actor_timeout_s); ended it with "
            "SIGKILL")

  def _restart(self, i: int, what: str) -> None:
    """Replaces dead or hung worker i by a new one in the state it had at the start of the
    iteration (`what` says what happened to it). A replacement that dies or hangs while it
    starts is one more restart."""
    while True:
      self.restarts.take(what)
      self._conns[i].close()
      self._spawn(i)
      try:
        self._receive(i, self.patience.deadline("start"))
        self._send(i, ("restore", self._states[i]))
        self._receive(i, self.patience.deadline("start"))
        return
      except _Died:
        what = self._death(i)
      except _Hung:
        what = self._end_hung(i, "start")

  def _ensure_started(self, num_variables: int):
    if self._shared is None:
      self._start(num_variables)

  def _begin(self, variables: np.ndarray, command: str, arguments: list) -> None:
    self._ensure_started(variables.size)
    self._shared.arrays["variables"][:] = variables
    self._in_flight = (command, arguments)
    self._sent = [time.monotonic()] * len(arguments)
    for i, argument in enumerate(arguments):
      try:
        self._send(i, (command, argument))
      except _Died:
        self._restart(i, self._death(i))
        self._send(i, (command, argument))

  def _end(self) -> list:
    command, arguments = self._in_flight
    results = {}
    for i, argument in enumerate(arguments):
      while i not in results:
        try:
          results[i] = self._receive(i, self._sent[i] + self.patience.seconds(command))
          self.patience.answered(command, time.monotonic() - self._sent[i])
          continue
        except _Died:
          self._restart(i, self._death(i))
        except _Hung:
          self._restart(i, self._end_hung(i, command))
        self._send(i, (command, argument))
        self._sent[i] = time.monotonic()
    self._in_flight = None
    return [results[i] for i in range(len(arguments))]

  def begin_collect(self, variables: np.ndarray) -> None:
    self._begin(variables, "collect", [None] * len(self.plan.recipes))

  def end_collect(self) -> Rollout:
    results = self._end()
    self._buffer.episodes = [e for episodes, _ in results for e in episodes]
    self._states = [state for _, state in results]
    return self._buffer

  def evaluate(self, variables: np.ndarray, seeds: list[int]) -> list[float]:
    parts = split(seeds, len(self.plan.recipes))
    return [r for part in self._round(variables, "evaluate", parts) for r in part]

  def start(self, variables: np.ndarray) -> None:
    self._ensure_started(variables.size)

  def _started(self) -> bool:
    return self._shared is not None

  def _push_states(self, states: list) -> None:
    for i, state in enumerate(states):
      self._ask(i, "restore", state)

  def close(self) -> None:
    for conn in self._conns:
      try:
        conn.send(("close", None))
      except (BrokenPipeError, OSError):
        pass
    for proc in self._procs:
      proc.join(timeout=10)
      if proc.is_alive():
        proc.terminate()
    self._procs, self._conns = [], []
    if self._shared is not None:
      self._buffer = None
      self._shared.close(unlink=True)
      self._shared = None
