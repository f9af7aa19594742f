"""Actors as Ray actors, on this machine or across a cluster.

Each Ray actor wraps the same Actor as the other runtimes, built from its picklable recipe where
Ray places it (one CPU each). Per iteration the parameter vector is put in Ray's object store
once and every actor reads it from there; each actor returns its slice of the rollout (numpy
arrays, through the object store) with its new state. A dead actor (node lost, process killed)
is replaced by a new one set to that state, which collects the iteration again with the same
parameter object, within the run's restart budget.

Ray is imported only here; `config.runtime.address` names a running cluster ("auto" or
"ray://host:port"), and when it is empty a local Ray instance is started for the run (or the
one already running in this process is used).
"""

import os
import socket
import sys
import threading
import time
import uuid

import numpy as np

from rlff.errors import UserError
from rlff.agent.rollout import FIELDS, Rollout
from rlff.runtime.base import ActorPlan, WorkerRuntime, place, split

ACTOR_NAME_PREFIX = "rlff-actor"


def import_ray():
  try:
    import ray
  except ImportError:
    raise UserError("runtime.kind=ray needs Ray: pip install -e .[ray]") from None
  return ray


CONNECT_SETTING = "runtime.connect_timeout_s"


def host_and_port(address: str) -> tuple[str, int] | None:
  """(host, port) of an address that names one ("10.0.0.5:6379", "ray://head:10001"); None for
  "" (a local instance) and "auto" (Ray's own lookup)."""
  rest = address.split("://", 1)[-1]
  host, sep, port = rest.rpartition(":")
  if not sep or not port.isdigit():
    return None
  return host.strip("[]") or "127.0.0.1", int(port)


def _probe(address: str, timeout_s: float) -> None:
  """A UserError within `timeout_s` where nothing answers at the address's host and port: Ray's
  own client retries such an address for minutes, printing its reconnect warnings."""
  target = host_and_port(address)
  if target is None:
    return
  try:
    socket.create_connection(target, timeout=timeout_s).close()
  except OSError as e:
    raise UserError(f"cannot reach the Ray cluster at {address}: nothing answered at "
                    f"{target[0]}:{target[1]} within {timeout_s:g} s ({e.strerror or e}); check "
                    f"runtime.address, or wait longer with {CONNECT_SETTING}") from None


def _watchdog(address: str, timeout_s: float) -> threading.Timer:
  """Ends the process in one line where Ray's own connection outlives `timeout_s` (something
  answers at the address but no cluster completes the handshake); nothing is written then."""
  def expire():
    sys.stderr.write(f"error: the Ray cluster at {address or 'a local instance'} did not "
                     f"complete a connection within {timeout_s:g} s; check runtime.address, or "
                     f"wait longer with {CONNECT_SETTING}\n")
    sys.stderr.flush()
    os._exit(2)
  timer = threading.Timer(timeout_s, expire)
  timer.daemon = True
  return timer


def connect(address: str = "", timeout_s: float = 30.0, **options) -> bool:
  """Joins the Ray cluster at `address` ("auto", "ray://host:10001"), or starts a local instance
  when it is empty, unless this process is connected already; True if this call connected (the
  caller then shuts Ray down). Quiet: no dashboard, no worker logs on the driver. Bounded: an
  address where nothing answers, or a connection that does not complete, ends within
  `timeout_s` (runtime.connect_timeout_s) in one line; a local instance gets twice that."""
  ray = import_ray()
  if ray.is_initialized():
    return False
  _probe(address, timeout_s)
  watchdog = _watchdog(address, timeout_s if address else 2 * timeout_s)
  watchdog.start()
  try:
    ray.init(address=address or None, include_dashboard=False, log_to_driver=False,
             configure_logging=False, **options)
  except (ConnectionError, ValueError, RuntimeError) as e:
    where = f"the Ray cluster at {address}" if address else "a local Ray instance"
    raise UserError(f"cannot start or reach {where}: {str(e).strip().splitlines()[0]}") from None
  finally:
    watchdog.cancel()
  return True


class RemoteActor:
  """What runs inside a Ray actor: an Actor and its own rollout buffer."""

  def __init__(self, recipe, unroll_length: int, num_envs: int, obs_dim: int, act_dim: int):
    import torch
    torch.set_num_threads(1)
    self.actor = recipe()
    self.buffer = Rollout.zeros(unroll_length, num_envs, obs_dim, act_dim)

  def collect(self, variables: np.ndarray):
    """(rollout arrays, finished episodes, the actor's state after the unroll)."""
    self.actor.update(np.array(variables))  # The object store's array is read-only.
    episodes = self.actor.unroll(self.buffer)
    return {k: getattr(self.buffer, k) for k in FIELDS}, episodes, self.actor.save()

  def evaluate(self, variables: np.ndarray, seeds: list[int]) -> list[float]:
    return self.actor.evaluate(np.array(variables), seeds)

  def save(self):
    return self.actor.save()

  def restore(self, state) -> None:
    self.actor.restore(state)

  def pid(self) -> int:
    import os
    return os.getpid()


class RayRuntime(WorkerRuntime):

  def __init__(self, plan: ActorPlan, max_restarts: int = 0, address: str = "",
               actor_timeout_s: float = 0.0, connect_timeout_s: float = 30.0):
    super().__init__(plan, max_restarts, actor_timeout_s)
    self.address, self.connect_timeout_s = address, connect_timeout_s
    self._ray = import_ray()
    self._started_ray = False
    self._handles = []
    self._remote = None  # The Ray actor class, declared once Ray is up (_start).
    self._name = f"{ACTOR_NAME_PREFIX}-{uuid.uuid4().hex[:8]}"
    self._buffer = Rollout.zeros(plan.unroll_length, plan.num_envs, plan.obs_dim,
                                 plan.act_dim)

  def _spawn(self, i: int):
    handle = self._remote.options(name=f"{self._name}-{i}").remote(
        self.plan.recipes[i], self.plan.unroll_length, self.plan.envs_per_actor[i],
        self.plan.obs_dim, self.plan.act_dim)
    place(self._handles, i, handle)
    return handle

  def start(self, variables: np.ndarray) -> None:
    if self._handles:
      return
    self._started_ray = connect(self.address, self.connect_timeout_s)
    self._remote = self._ray.remote(num_cpus=1, max_restarts=0)(RemoteActor)
    for i in range(len(self.plan.recipes)):
      self._spawn(i)
    self._states = self._ray.get([h.save.remote() for h in self._handles],
                                 timeout=self.patience.seconds("start"))

  def _restart(self, i: int, what: str) -> None:
    """Ends actor i for good (ray.kill: dead, or hung past its deadline) and starts a new one
    in its state at the start of the iteration."""
    self.restarts.take(what)
    try:
      self._ray.kill(self._handles[i], no_restart=True)
    except Exception:  # noqa: BLE001  (an actor already gone raises Ray's error of the day)
      pass  # Already gone.
    handle = self._spawn(i)
    self._ray.get(handle.restore.remote(self._states[i]),
                  timeout=self.patience.seconds("start"))

  def _begin(self, variables: np.ndarray, method: str, arguments: list) -> None:
    self.start(variables)
    params = self._ray.put(variables)  # Once per iteration, read by every actor.
    call = lambda i: getattr(self._handles[i], method).remote(params, *arguments[i])
    self._in_flight = (method, call, [call(i) for i in range(len(self._handles))])
    self._sent = [time.monotonic()] * len(self._handles)

  def _end(self) -> list:
    method, call, futures = self._in_flight
    results = []
    for i in range(len(futures)):
      while True:
        wait = self._sent[i] + self.patience.seconds(method) - time.monotonic()
        try:
          results.append(self._ray.get(futures[i], timeout=max(wait, 0.0)))
          self.patience.answered(method, time.monotonic() - self._sent[i])
          break
        except self._ray.exceptions.RayActorError as e:
          self._restart(i, f"actor {i} ({self._name}-{i}) died ({type(e).__name__})")
        except self._ray.exceptions.GetTimeoutError:
          self._restart(i, f"actor {i} ({self._name}-{i}) gave no answer to {method} within "
                           f"{self.patience.seconds(method):.0f} s (runtime.actor_timeout_s); "
                           "ended it with ray.kill")
        futures[i] = call(i)
        self._sent[i] = time.monotonic()
    self._in_flight = None
    return results

  def evaluate(self, variables: np.ndarray, seeds: list[int]) -> list[float]:
    parts = split(seeds, len(self.plan.recipes))
    answers = self._round(variables, "evaluate", [(part,) for part in parts])
    return [r for answer in answers for r in answer]

  def begin_collect(self, variables: np.ndarray) -> None:
    self._begin(variables, "collect", [()] * len(self.plan.recipes))

  def end_collect(self) -> Rollout:
    episodes, states = [], []
    for (start, stop), (arrays, actor_episodes, state) in zip(self.plan.env_ranges(), self._end()):
      out = self._buffer.env_slice(start, stop)
      for key in FIELDS:
        getattr(out, key)[...] = arrays[key]
      episodes += actor_episodes
      states.append(state)
    self._states = states
    self._buffer.episodes = episodes
    return self._buffer

  def _started(self) -> bool:
    return bool(self._handles)

  def _push_states(self, states: list) -> None:
    self._ray.get([h.restore.remote(s) for h, s in zip(self._handles, states)])

  def close(self) -> None:
    for handle in self._handles:
      try:
        self._ray.kill(handle, no_restart=True)
      except Exception:  # noqa: BLE001  (closing: an actor already gone is what we want)
        pass
    self._handles = []
    if self._started_ray:
      self._ray.shutdown()
      self._started_ray = False
