"""The programs faults are injected into, and the three checks at every point:

  one line   the program ends with the one line the launch scripts print (rlff.errors.one_line:
             what failed and where), or finishes as if nothing had failed; never a traceback;
  whole      what was on disk stays whole: metrics.csv's rows are the uninterrupted run's first
             rows, config.json is the run's, `latest` names a checkpoint that loads (or there
             is none yet);
  resume     the same command once the fault is lifted (with --resume where a checkpoint was
             written) writes the uninterrupted run's metrics exactly.

A run here is a tiny in-process one (eager update, no TensorBoard), so that a test can go
through every point in seconds.
"""

import csv
import json
import pathlib
import tempfile

from faults import injector
from rlff.errors import one_line
from rlff.training import checkpoint
from rlff.training.train import train


def metrics(run_dir) -> list[dict]:
  """metrics.csv's rows without the timing columns ([] before it exists)."""
  path = pathlib.Path(run_dir) / "metrics.csv"
  if not path.exists():
    return []
  with open(path, newline="") as f:
    return [{k: v for k, v in row.items() if k != "wall_time" and not k.startswith("perf/")}
            for row in csv.DictReader(f)]


def _config_json(run_dir):
  path = pathlib.Path(run_dir) / "config.json"
  return json.loads(path.read_text()) if path.exists() else None


class RunCase:
  """A run of `config` (and, with `resumed`, its resume after a stop at `stop_step`)."""

  def __init__(self, config, resumed: bool = False, stop_step: int = 0):
    self.config, self.resumed, self.stop_step = config, resumed, stop_step
    self.name = "resume" if resumed else "run"
    with tempfile.TemporaryDirectory() as run_dir:
      train(config, run_dir, tensorboard=False)
      self.reference, self.reference_config = metrics(run_dir), _config_json(run_dir)

  def prepare(self, run_dir) -> None:
    """A resumed case starts from a run stopped with a checkpoint at `stop_step`."""
    if self.resumed:
      train(self.config, run_dir, tensorboard=False,
            callback=lambda row: row["step"] >= self.stop_step)

  def program(self, run_dir):
    return lambda: train(self.config, run_dir, resume=self.resumed, tensorboard=False)

  def points(self) -> dict:
    with tempfile.TemporaryDirectory() as run_dir:
      self.prepare(run_dir)
      return injector.record(self.program(run_dir))

  def check(self, point, calls: int, code: int) -> dict:
    """The three checks at `point`, failing with `code`: {"fired", "ended", "whole",
    "resumed"}, each a short text; "ok" where a check holds."""
    with tempfile.TemporaryDirectory() as run_dir:
      self.prepare(run_dir)
      error, fired = injector.inject(self.program(run_dir), point, calls, code)
      line = None if error is None else one_line(error)
      ended = ("completed" if error is None else f"one line: {line}" if line is not None
               else f"traceback: {type(error).__name__}: {error}")
      whole = self._whole(run_dir)
      # The same command again, with --resume where a checkpoint was written (the advice the
      # one line gives either way).
      written = (pathlib.Path(run_dir) / "checkpoints" / checkpoint.LATEST).exists()
      train(self.config, run_dir, resume=written, tensorboard=False)
      resumed = "ok" if metrics(run_dir) == self.reference else "differs"
    return {"fired": fired, "ended": ended, "whole": whole, "resumed": resumed}

  def _whole(self, run_dir) -> str:
    rows = metrics(run_dir)
    if rows != self.reference[:len(rows)]:
      return "metrics.csv is not the run's first rows"
    stored = _config_json(run_dir)
    if stored is not None and stored != self.reference_config:
      return "config.json differs"
    directory = pathlib.Path(run_dir) / "checkpoints"
    if (directory / checkpoint.LATEST).exists():
      found = checkpoint.latest(directory)
      if found is None:
        return "latest names no checkpoint that loads"
      checkpoint.load(found)
    return "ok"
