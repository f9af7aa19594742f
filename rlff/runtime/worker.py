"""The worker process's side of rlff.runtime.processes: the shared-memory block it reads the
parameters from and writes its slice of the rollout into, and the loop that answers the
learner's commands (collect, evaluate, save, restore, close) over a pipe.

A worker runs one torch thread and ignores SIGINT, so Ctrl-C reaches only the learner, which
saves a checkpoint and shuts the workers down.
"""

import signal
import traceback
from multiprocessing import shared_memory

import numpy as np

from rlff.agent.rollout import FIELDS, Rollout
from rlff.envs import PhysicsError


class SharedArrays:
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


def serve(conn, recipe, shm_name: str, shapes: dict, env_range: tuple[int, int]):
  """A worker process's whole life: build the actor from its recipe, attach the shared block,
  then answer the learner's commands until it closes the pipe. Failures go back up the pipe:
  a diverged physics as the run's own error, anything else with its traceback."""
  signal.signal(signal.SIGINT, signal.SIG_IGN)
  import torch
  torch.set_num_threads(1)
  shared = None
  try:
    actor = recipe()
    shared = SharedArrays(shapes, name=shm_name)
    rollout = Rollout(**{k: shared.arrays[k] for k in FIELDS}).env_slice(*env_range)
    variables = shared.arrays["variables"]
    conn.send(("ready", None))
    while True:
      command, argument = conn.recv()
      if command == "collect":
        actor.update(variables.copy())
        episodes = actor.unroll(rollout)
        conn.send(("ok", (episodes, actor.save())))
      elif command == "evaluate":
        conn.send(("ok", actor.evaluate(variables.copy(), argument)))
      elif command == "save":
        conn.send(("ok", actor.save()))
      elif command == "restore":
        actor.restore(argument)
        conn.send(("ok", None))
      elif command == "close":
        break
  except (EOFError, KeyboardInterrupt):
    pass
  except PhysicsError as e:  # The run's to report (it stops with one line), not a bug.
    conn.send(("diverged", str(e)))
  except Exception:  # noqa: BLE001  (any failure goes to the learner, with its traceback)
    conn.send(("error", traceback.format_exc()))
  finally:
    if shared is not None:
      shared.close()
