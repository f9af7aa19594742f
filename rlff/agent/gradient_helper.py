"""A second process for the numpy update: it computes the gradient of each minibatch's second
half while the learner computes the first, so the update uses both cores while the actors
wait (`runtime.learner_processes=2`).

Why a process and not a thread: the gradient is ~60 numpy calls a minibatch, and two threads
serialize on the interpreter between them (measured: no faster than one). The parameters, the
minibatch and the helper's gradient live in shared memory; each step is one semaphore each
way, polled rather than slept on while an update runs.

The split does not depend on the helper being there: a minibatch's gradient is the sum of its
two halves' in a fixed order, and while the helper starts up or after it has died the learner
computes the second half itself, so a run's numbers are the same with or without it.
"""

import copy
import functools
import multiprocessing as mp
import time

import numpy as np
from absl import logging

from rlff.agent import ppo_numpy


def _shared(size: int) -> tuple:
  raw = mp.get_context("spawn").RawArray("f", size)
  return raw, np.frombuffer(raw, np.float32)


class Halves:
  """Shared buffers of one update layout: parameters, a minibatch, the second half's gradient."""

  def __init__(self, params: int, rows: int, columns: int):
    self.rows, self.columns = rows, columns
    (self._raw_value, self.value) = _shared(params)
    (self._raw_grad, self.grad) = _shared(params)
    (self._raw_minibatch, flat) = _shared(rows * columns)
    self.minibatch = flat.reshape(rows, columns)
    self.half = rows // 2

  def raws(self) -> tuple:
    """The shared arrays, to hand to the helper process."""
    return self._raw_value, self._raw_grad, self._raw_minibatch


_SPIN_SECONDS = 0.002  # Polling, not sleeping, for this long after a step: waking a sleeping
                      # process costs tens of microseconds, and within an update the next
                      # request comes up to half a millisecond after the last (0.5 ms measured
                      # slower: the helper fell asleep between steps).


def _wait(semaphore, spin_seconds: float, alive=None) -> bool:
  """Acquires `semaphore`, polling for `spin_seconds` before blocking (or, with `alive`,
  polling until it is acquired or `alive()` is false: then False)."""
  start = time.perf_counter()
  checks = 0
  while not semaphore.acquire(False):
    checks += 1
    if alive is not None:
      if checks % 2000 == 0 and not alive():
        return False
    elif time.perf_counter() - start > spin_seconds:
      semaphore.acquire()
      break
  return True


def _serve(ready, request, done, quit_flag, raws, params: int, rows: int, columns: int,
           make_gradient) -> None:
  """The helper's loop: on each request, the second half's gradient into the shared buffer."""
  import threadpoolctl  # pylint: disable=g-import-not-at-top
  import torch  # pylint: disable=g-import-not-at-top
  torch.set_num_threads(1)  # One core each: the learner has the other.
  threadpoolctl.threadpool_limits(1, user_api="blas")
  value = np.frombuffer(raws[0], np.float32)
  grad = np.frombuffer(raws[1], np.float32)
  minibatch = np.frombuffer(raws[2], np.float32).reshape(rows, columns)
  losses = np.frombuffer(raws[3], np.float64)
  gradient, views, split = make_gradient(rows - rows // 2, grad, value)
  ready.release()
  while True:
    _wait(request, _SPIN_SECONDS)
    if quit_flag.value:
      return
    losses[:] = gradient(views, *split(minibatch[rows // 2:]), total=rows)
    done.release()


class Helper:
  """The helper process and the learner's side of the protocol (semaphores: their
  acquire/release order the shared buffers' writes on every architecture);
  `compute_locally` stands in for a helper that died."""

  def __init__(self, halves: Halves, make_gradient, compute_locally):
    self.halves, self.compute_locally = halves, compute_locally
    context = mp.get_context("spawn")
    self._ready, self._request, self._done = (context.Semaphore(0), context.Semaphore(0),
                                              context.Semaphore(0))
    self._quit = context.RawValue("b", 0)
    self._raw_losses = context.RawArray("d", 2)
    self._losses = np.frombuffer(self._raw_losses, np.float64)
    self._process = context.Process(
        target=_serve, daemon=True, name="rlff-gradient-helper",
        args=(self._ready, self._request, self._done, self._quit,
              (*halves.raws(), self._raw_losses), halves.value.size, halves.rows,
              halves.columns, make_gradient))
    self._process.start()
    self.alive, self.started, self._requested = True, False, False
    self.served = 0  # Half-minibatches the helper computed.

  def begin(self) -> None:
    """The minibatch is in halves.minibatch: the helper starts on its second half (once it has
    started up; until then the learner computes both halves, the same numbers)."""
    self.started = self.started or (self.alive and self._ready.acquire(False))
    self._requested = self.started and self.alive
    if self._requested:
      self._request.release()

  def wait_until_ready(self, timeout: float = 60.0) -> bool:
    """Blocks until the helper has started up (the updates before run on one core)."""
    self.started = self.started or (self.alive and self._ready.acquire(timeout=timeout))
    return self.started

  def end(self) -> tuple[float, float]:
    """The second half's (L_pi, L_V) terms, its gradient in halves.grad."""
    if not self._requested:
      return self.compute_locally()
    if _wait(self._done, 0.0, alive=self._process.is_alive):
      self.served += 1
      return float(self._losses[0]), float(self._losses[1])
    if self.alive:
      logging.warning("the gradient helper process died (exit code %s); the learner computes "
                      "both halves from here on (the same numbers, on one core)",
                      self._process.exitcode)
      self.alive = False
    return self.compute_locally()

  def close(self) -> None:
    if self.alive:
      self._quit.value = 1
      self._request.release()
    self._process.join(timeout=5)
    if self._process.is_alive():
      self._process.kill()
      self._process.join()
    self.alive = False


def _helper_gradient(agent, activation, clip_eps, value_coef, entropy_coef, obs_dim, act_dim,
                     rows, grad, value):
  """What the helper process computes with: a Gradient of its rows on the shared buffers."""
  layout = ppo_numpy.Layout(agent)
  gradient = ppo_numpy.Gradient(layout, activation, rows, clip_eps, value_coef, entropy_coef,
                                grad)
  return gradient, layout.views(value), lambda m: ppo_numpy.columns(m, obs_dim, act_dim)


class TwoProcesses:
  """ppo_numpy.Update's split of each minibatch's gradient: first half + second half, the
  second computed by a Helper (started at the first update, kept for the run)."""

  def __init__(self):
    self._helper, self._key = None, None

  def prepare(self, agent, layout, width: int, size: int, settings: tuple, obs_dim: int,
              act_dim: int):
    """(the flat parameters and the minibatch buffer, both in shared memory; a step: params ->
    ((L_pi, L_V), gradient) of the minibatch in the buffer)."""
    key = (layout.size, size, width, settings, obs_dim, act_dim)  # What the helper was made for.
    if self._helper is None or self._key != key:
      self.close()
      halves = Halves(layout.size, size, width)
      make = functools.partial(_helper_gradient, copy.deepcopy(agent), *settings, obs_dim,
                               act_dim)
      second, second_params, split = make(size - halves.half, halves.grad, halves.value)
      self._helper = Helper(halves, make, lambda: second(
          second_params, *split(halves.minibatch[halves.half:]), total=size))
      self._key = key
    halves, helper = self._helper.halves, self._helper
    halves.value[:] = ppo_numpy.read_flat(layout, lambda p: p)
    first = ppo_numpy.Gradient(layout, settings[0], halves.half, *settings[1:])

    def step(params):
      helper.begin()
      first_losses = first(params, *ppo_numpy.columns(halves.minibatch[:halves.half], obs_dim,
                                                      act_dim), total=size)
      second_losses = helper.end()
      first.grad += halves.grad
      return ((first_losses[0] + second_losses[0], first_losses[1] + second_losses[1]),
              first.grad)
    return halves.value, halves.minibatch, step

  def close(self) -> None:
    if self._helper is not None:
      self._helper.close()
      self._helper = None
