"""One worker process per actor on this machine, sharing memory with the learner.

Parameters and rollouts never travel through pipes: the learner writes the flat parameter
vector into shared memory once per iteration and each worker writes its environments' slice of
the rollout in place. Pipes carry only commands and the small list of finished episodes.
Workers run one torch thread each and ignore SIGINT, so Ctrl-C reaches only the learner, which
saves a checkpoint and shuts them down.
"""

import multiprocessing as mp
import signal
import traceback
from multiprocessing import shared_memory

import numpy as np

from rlff.rollout import FIELDS, Rollout, field_shapes
from rlff.runtime.base import ActorLayout, Runtime


class _SharedArrays:
  """Named numpy arrays in one shared-memory block, attachable from another process."""

  def __init__(self, shapes: dict, name: str | None = None):
    self.shapes = shapes
    offsets, total = {}, 0
    for key, (shape, dtype) in shapes.items():
      offsets[key] = total
      total += int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
      total = (total + 63) // 64 * 64
    self.shm = shared_memory.SharedMemory(name=name, create=name is None, size=max(total, 1))
    self.arrays = {key: np.ndarray(shape, dtype, buffer=self.shm.buf, offset=offsets[key])
                   for key, (shape, dtype) in shapes.items()}

  def close(self, unlink: bool = False):
    self.arrays = {}
    self.shm.close()
    if unlink:
      self.shm.unlink()


def _worker(conn, recipe, shm_name: str, shapes: dict, env_range: tuple[int, int]):
  signal.signal(signal.SIGINT, signal.SIG_IGN)
  import torch  # pylint: disable=g-import-not-at-top
  torch.set_num_threads(1)
  shared = None
  try:
    actor = recipe()
    shared = _SharedArrays(shapes, name=shm_name)
    rollout = Rollout(**{k: shared.arrays[k] for k in FIELDS}).env_slice(*env_range)
    variables = shared.arrays["variables"]
    conn.send(("ready", None))
    while True:
      command, argument = conn.recv()
      if command == "collect":
        actor.update(variables.copy())
        conn.send(("ok", actor.unroll(rollout)))
      elif command == "get_state":
        conn.send(("ok", actor.get_state()))
      elif command == "set_state":
        actor.set_state(argument)
        conn.send(("ok", None))
      elif command == "close":
        break
  except (EOFError, KeyboardInterrupt):
    pass
  except Exception:  # pylint: disable=broad-except
    conn.send(("error", traceback.format_exc()))
  finally:
    if shared is not None:
      shared.close()


class WorkerError(RuntimeError):
  """An actor process failed; carries its traceback."""


class ProcessRuntime(Runtime):

  def __init__(self, layout: ActorLayout):
    self.layout = layout
    shapes = field_shapes(layout.unroll_length, layout.num_envs, layout.obs_dim, layout.act_dim)
    self._shapes = shapes
    self._shared = None
    self._procs, self._conns = [], []

  def _start(self, num_variables: int):
    shapes = dict(self._shapes, variables=((num_variables,), np.float32))
    self._shared = _SharedArrays(shapes)
    context = mp.get_context("spawn")
    for recipe, env_range in zip(self.layout.recipes, self.layout.env_ranges()):
      parent, child = context.Pipe()
      proc = context.Process(target=_worker, daemon=True,
                             args=(child, recipe, self._shared.shm.name, shapes, env_range))
      proc.start()
      child.close()
      self._procs.append(proc)
      self._conns.append(parent)
    self._gather()
    self._buffer = Rollout(**{k: self._shared.arrays[k] for k in FIELDS})

  def _gather(self) -> list:
    results = []
    for i, conn in enumerate(self._conns):
      try:
        status, value = conn.recv()
      except EOFError as e:
        raise WorkerError(f"actor {i} died (exit code {self._procs[i].exitcode})") from e
      if status == "error":
        raise WorkerError(f"actor {i} failed:\n{value}")
      results.append(value)
    return results

  def _broadcast(self, command, arguments=None):
    for i, conn in enumerate(self._conns):
      conn.send((command, None if arguments is None else arguments[i]))
    return self._gather()

  def _ensure_started(self, num_variables: int):
    if self._shared is None:
      self._start(num_variables)

  def collect(self, variables: np.ndarray) -> Rollout:
    self._ensure_started(variables.size)
    self._shared.arrays["variables"][:] = variables
    episodes = self._broadcast("collect")
    self._buffer.episodes = [e for actor_episodes in episodes for e in actor_episodes]
    return self._buffer

  def start(self, variables: np.ndarray) -> None:
    self._ensure_started(variables.size)

  def get_actor_states(self) -> list:
    if self._shared is None:
      raise RuntimeError("runtime not started")
    return self._broadcast("get_state")

  def set_actor_states(self, states: list) -> None:
    if self._shared is None:
      raise RuntimeError("runtime not started: call start(variables) first")
    self._broadcast("set_state", states)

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
