"""What a run keeps count of between iterations, and when it evaluates, checkpoints and reports.

`Progress` is saved in every checkpoint, so a resumed run evaluates and checkpoints at the steps
an uninterrupted one would.
"""

import dataclasses
import signal
import time

from absl import logging

from rlff.errors import UserError


@dataclasses.dataclass
class Progress:
  """Counters saved with each checkpoint."""
  step: int = 0
  iteration: int = 0
  next_eval: int = 0
  next_checkpoint: int = 0
  wall_time: float = 0.0
  best_eval: float = float("-inf")


def due(step: int, next_step: int, every: int) -> bool:
  """Whether a periodic event scheduled at `next_step` is due at `step` (every = 0: never)."""
  return bool(every) and step >= next_step


def advance(step: int, next_step: int, every: int) -> int:
  """The first multiple of `every` past `step`, from `next_step` (an iteration may pass several)."""
  while every and next_step <= step:
    next_step += every
  return next_step


def next_evaluation(step: int, total_steps: int, every: int, early_every: int,
                    final_evaluations: int) -> int:
  """The step the evaluation after one at `step` is due at.

  A run's final return is the mean of its last `final_evaluations` evaluations, `every` steps
  apart, so only that stretch needs them dense; before it they are `early_every` apart (0: every
  `every` throughout), enough to draw the curve. Each evaluation costs as many environment
  steps as a few iterations of training, so this is most of what evaluation costs a run.
  """
  dense = advance(step, 0, every)
  if not every or not early_every or early_every <= every:
    return dense
  stretch = advance(total_steps - (final_evaluations - 1) * every - 1, 0, every)
  if dense >= stretch:
    return dense
  return min(advance(step, 0, early_every), stretch)


class ProgressLine:
  """A log line every `every_seconds`, on the last iteration and when stopping."""

  def __init__(self, total_steps: int, every_seconds: float = 10.0):
    self.total_steps, self.every_seconds = total_steps, every_seconds
    self._last = time.perf_counter()

  def maybe_log(self, progress: Progress, train_return, eval_return, force: bool) -> None:
    if not force and time.perf_counter() - self._last <= self.every_seconds:
      return
    self._last = time.perf_counter()
    sps = progress.step / max(progress.wall_time, 1e-9)
    eta = max(0, self.total_steps - progress.step) / max(sps, 1e-9)
    logging.info("step %d/%d  %.0f steps/s  ETA %s  train return %s  eval return %s",
                 progress.step, self.total_steps, sps, duration(eta), _fmt(train_return),
                 _fmt(eval_return))


def duration(seconds: float) -> str:
  seconds = max(0, int(seconds))
  return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def _fmt(value) -> str:
  return "-" if value is None else f"{value:.1f}"


class StopRequest:
  """Turns SIGINT/SIGTERM into a flag checked between iterations. A second signal aborts at
  once, wherever the run is (a checkpoint being written included: it is written to a temporary
  file and renamed, so the newest complete one stays), as a one-line UserError, not a
  KeyboardInterrupt's traceback."""

  def __init__(self):
    self.requested = False
    self._previous = {}

  def __enter__(self):
    for sig in (signal.SIGINT, signal.SIGTERM):
      self._previous[sig] = signal.signal(sig, self._handle)
    return self

  def _handle(self, signum, frame):
    del frame
    if self.requested:
      raise UserError(f"{signal.Signals(signum).name} received again: stopped at once; the "
                      "newest complete checkpoint is kept (continue with --resume)")
    logging.warning("%s received: finishing this iteration, saving a checkpoint, exiting",
                    signal.Signals(signum).name)
    self.requested = True

  def __exit__(self, *exc):
    for sig, handler in self._previous.items():
      signal.signal(sig, handler)
