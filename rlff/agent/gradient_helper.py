"""A second process for the numpy update: it computes the gradient of each minibatch's second
half while the learner computes the first, so the update uses both cores while the actors
wait (`runtime.learner_processes=2`).

Why a process and not a thread: the gradient is ~60 calls a minibatch, and two threads
serialize on the interpreter between them (measured: no faster than one). Why it replicates
the optimizer: the two processes exchange only their halves' gradients each step and both
take the same Adam step on the sum (the same arithmetic on the same numbers, so the same
parameters bit for bit), so each gathers its own half of each minibatch: what crosses between
the cores' caches every step is one gradient each way, not also the parameters and the
minibatch; the batch, the minibatch orders and the optimizer's state cross once an update.
Each step is one semaphore each way, polled rather than slept on while an update runs.

The split does not depend on the helper being there: a minibatch's gradient is the sum of its
two halves' in a fixed order, and while the helper starts up or after it has died the learner
computes the second half itself, so a run's numbers are the same with or without it.
"""

import copy
import functools
import multiprocessing as mp
import time

import numpy as np
import torch
from absl import logging

from rlff.agent import ppo_gradient, ppo_numpy

_SPIN_SECONDS = 0.002  # Polling, not sleeping, for this long: waking a sleeping process
                      # costs tens of microseconds, and within an update the other's signal
                      # comes up to half a millisecond later (0.5 ms measured slower).
# control: the optimizer's settings and step count, the step parity, the gradient clip.
_STEP, _LR, _BETA1, _BETA2, _EPS, _MAX_NORM, _PARITY = range(7)


class Shared:
  """Shared memory of one update shape: once an update the packed batch, the minibatch orders
  and the optimizer's state; each step each half's gradient and losses (two slots, by step
  parity, so a process can write its next step's while the other still reads this one's)."""

  def __init__(self, params: int, width: int, n: int, epochs: int):
    context = mp.get_context("spawn")
    self.raws = (context.RawArray("f", width * n), context.RawArray("q", epochs * n),
                 context.RawArray("f", 3 * params), context.RawArray("d", 7),
                 context.RawArray("f", 2 * 2 * params), context.RawArray("d", 2 * 2 * 2))
    self.shape = (params, width, n, epochs)
    self.views()

  def views(self) -> None:
    params, width, n, epochs = self.shape
    view = lambda raw, dtype, shape: np.frombuffer(raw, dtype).reshape(shape)
    self.packed = view(self.raws[0], np.float32, (n, width))
    self.orders = view(self.raws[1], np.int64, (epochs, n))
    self.state = view(self.raws[2], np.float32, (3, params))  # value, exp_avg, exp_avg_sq
    self.control = view(self.raws[3], np.float64, (7,))
    self.grads = view(self.raws[4], np.float32, (2, 2, params))  # [parity, half]
    self.losses = view(self.raws[5], np.float64, (2, 2, 2))

  def __getstate__(self):
    return {"raws": self.raws, "shape": self.shape}

  def __setstate__(self, state):
    self.raws, self.shape = state["raws"], state["shape"]
    self.views()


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


def _serve(ready, start, learner_done, helper_done, quit_flag, shared: Shared, agent,
           settings: tuple, size: int) -> None:
  """The helper's loop: each update, the epochs on a replica of the optimizer, computing the
  second half of each minibatch and summing the learner's first half into each step."""
  import threadpoolctl  # pylint: disable=g-import-not-at-top
  torch.set_num_threads(1)  # One core each: the learner has the other.
  threadpoolctl.threadpool_limits(1, user_api="blas")
  torch.set_flush_denormal(True)  # As the learner's update runs (ppo_numpy.denormals_flushed).
  layout = ppo_gradient.Layout(agent)
  value, exp_avg, exp_avg_sq = (np.empty_like(x) for x in shared.state)
  packed = np.empty_like(shared.packed)
  second = ppo_numpy.Share(layout, value, packed, size // 2, size, size, settings)
  total = np.empty_like(value)
  ready.release()
  while True:
    _wait(start, _SPIN_SECONDS)
    if quit_flag.value:
      return
    for replica, state in zip((value, exp_avg, exp_avg_sq), shared.state):
      replica[:] = state
    packed[:] = shared.packed
    c = shared.control.tolist()  # Python floats, as the learner's: numpy's would promote.
    adam = ppo_numpy.FlatAdam(value, exp_avg, exp_avg_sq, c[_STEP], c[_LR],
                              (c[_BETA1], c[_BETA2]), c[_EPS])
    parity = [int(c[_PARITY])]

    def step(index, centered, scale):
      p = parity[0]
      shared.losses[p, 1] = second(index, centered, scale)
      shared.grads[p, 1] = second.gradient.grad
      helper_done.release()
      _wait(learner_done, _SPIN_SECONDS)
      if quit_flag.value:
        raise SystemExit(0)
      parity[0] ^= 1
      return ppo_numpy.summed((shared.losses[p, 0], shared.grads[p, 0]),
                              (shared.losses[p, 1], shared.grads[p, 1]), total)
    ppo_numpy.run_epochs(packed, shared.orders, size, adam, c[_MAX_NORM], step)


class TwoProcesses:
  """ppo_numpy.Update's split of each minibatch's gradient: first half + second half, the
  second computed by a helper process (started at the first update, kept for the run)."""

  def __init__(self):
    self._process, self._key, self.alive, self.started = None, None, False, False
    self.served = 0  # Half-minibatches the helper computed.
    self._parity = 0

  def _start(self, agent, layout, packed, orders, size: int, settings: tuple) -> None:
    context = mp.get_context("spawn")
    self.shared = Shared(layout.size, packed.shape[1], packed.shape[0], len(orders))
    self._ready, self._start_update, self._learner_done, self._helper_done = (
        context.Semaphore(0) for _ in range(4))
    self._quit = context.RawValue("b", 0)
    self._process = context.Process(
        target=_serve, daemon=True, name="rlff-gradient-helper",
        args=(self._ready, self._start_update, self._learner_done, self._helper_done,
              self._quit, self.shared, copy.deepcopy(agent), settings, size))
    self._process.start()
    self.alive, self.started = True, False

  def wait_until_ready(self, timeout: float = 60.0) -> bool:
    """Blocks until the helper has started up (the updates before run on one core)."""
    self.started = self.started or (self.alive and self._ready.acquire(timeout=timeout))
    return self.started

  def _begin(self, adam, packed, orders, max_grad_norm: float) -> bool:
    """Hands the update to the helper, if it has started up (until then: False, and the
    learner computes both halves, the same numbers)."""
    self.started = self.started or (self.alive and self._ready.acquire(False))
    if not (self.started and self.alive):
      return False
    s = self.shared
    s.packed[:], s.orders[:] = packed, orders
    s.state[:] = adam.value, adam.exp_avg, adam.exp_avg_sq
    s.control[:] = (float(adam.step_count), adam.lr, adam.beta1, adam.beta2, adam.eps,
                    max_grad_norm, self._parity)
    self._start_update.release()
    return True

  def _second_from_helper(self):
    """The helper's (losses, gradient) of this step's second half, or None if it has died."""
    if _wait(self._helper_done, 0.0, alive=self._process.is_alive):
      self.served += 1
      return self.shared.losses[self._parity, 1], self.shared.grads[self._parity, 1]
    logging.warning("the gradient helper process died (exit code %s); the learner computes "
                    "both halves from here on (the same numbers, on one core)",
                    self._process.exitcode)
    self.alive = False
    return None

  def run(self, agent, layout, adam, packed: np.ndarray, orders: np.ndarray, size: int,
          settings: tuple, max_grad_norm: float) -> list:
    key = (layout.size, packed.shape, len(orders), size, settings)  # What the helper was made for.
    if self._process is None or self._key != key:
      self.close()
      self._start(agent, layout, packed, orders, size, settings)
      self._key = key
    helper = self._begin(adam, packed, orders, max_grad_norm)
    share = functools.partial(ppo_numpy.Share, layout, adam.value, packed, size=size,
                              settings=settings)
    first, local_second = share(0, size // 2), []
    total = np.empty_like(adam.value)

    def step(index, centered, scale):
      nonlocal helper
      p = self._parity
      losses = first(index, centered, scale)
      if helper:
        self.shared.losses[p, 0], self.shared.grads[p, 0] = losses, first.gradient.grad
        self._learner_done.release()
        second = self._second_from_helper()
        helper = second is not None
      if not helper:
        if not local_second:
          local_second.append(share(size // 2, size))
        second = local_second[0](index, centered, scale), local_second[0].gradient.grad
      self._parity ^= 1
      return ppo_numpy.summed((losses, first.gradient.grad), second, total)
    return ppo_numpy.run_epochs(packed, orders, size, adam, max_grad_norm, step)

  def close(self) -> None:
    if self._process is None:
      return
    if self.alive:
      self._quit.value = 1
      self._start_update.release()
      self._learner_done.release()
    self._process.join(timeout=5)
    if self._process.is_alive():
      self._process.kill()
      self._process.join()
    self._process, self.alive = None, False
