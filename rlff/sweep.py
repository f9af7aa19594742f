"""Sweeps: a grid of runs over tasks x methods x alphas x seeds, each a `launch/run.py` process.

A run is a subprocess so that one failing or killed run cannot take the others with it, and so
that a sweep is resumable from what is on disk alone: a run whose latest checkpoint reached its
steps is skipped, one with an earlier checkpoint is resumed (exactly, see rlff.experiment), and
one without a checkpoint starts over. Backends only decide where the commands execute.

Run directories: <root>/<task>/<variant>/alpha<alpha>/seed<seed>, where a variant is a method
name or a named set of overrides (e.g. `ppo-dense` = method ppo at alpha 1). Runs that resolve to
the same directory (ppo-dense at every alpha) are run once.
"""

import concurrent.futures
import dataclasses
import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import threading
import time

from rlff import checkpoint
from rlff.config import SHORT_KEYS
from rlff.envs.suite import parse_task
from rlff.errors import UserError
from rlff.shaping import METHODS

ROOT = pathlib.Path(__file__).resolve().parent.parent
RUN_SCRIPT = ROOT / "launch" / "run.py"
BUILTIN_VARIANTS = {"ppo-dense": {"method": "ppo", "alpha": 1}}
_CHECKPOINT_STEP = re.compile(r"ckpt-(\d+)\.pt$")


@dataclasses.dataclass(frozen=True)
class Run:
  task: str
  variant: str
  alpha: int
  seed: int
  settings: tuple  # ((key, text), ...): every config field this run sets, in order.
  run_dir: pathlib.Path

  @property
  def name(self) -> str:
    return f"{self.task}/{self.variant}/alpha{self.alpha}/seed{self.seed}"

  def command(self, resume: bool, python: str = sys.executable) -> list[str]:
    """The `launch/run.py` command line: short keys in the config string, the rest as flags."""
    domain_file = ROOT / "configs" / f"{parse_task(self.task)[0]}.py"
    config_file = domain_file if domain_file.exists() else ROOT / "configs" / "base.py"
    short = ",".join(f"{k}={v}" for k, v in self.settings if k in SHORT_KEYS)
    longs = [f"--config.{k}={v}" for k, v in self.settings if k not in SHORT_KEYS]
    return [python, str(RUN_SCRIPT), f"--config={config_file}:{short}", *longs,
            f"--run_dir={self.run_dir}", *(["--resume"] if resume else [])]


def grid(root, tasks, methods, seeds, alphas, steps=None, settings=(), variants=None) -> list[Run]:
  """The runs of a sweep, in order, without duplicates. `settings` apply to every run;
  a variant's own settings win over the grid's alpha and method."""
  variants = {**BUILTIN_VARIANTS, **(variants or {})}
  if not (tasks and methods and seeds and alphas):
    raise UserError("a sweep needs at least one task, method, seed and alpha")
  for task in tasks:
    parse_task(task)
  for name in methods:
    if name not in METHODS and name not in variants:
      raise UserError(f"unknown method or variant {name!r}; expected one of "
                      f"{', '.join([*METHODS, *variants])}")
  runs, seen = [], set()
  for task in tasks:
    for name in methods:
      for alpha in alphas:
        for seed in seeds:
          own = dict(variants.get(name, {"method": name}))
          fields = {"task": task, "method": own.pop("method", name), "alpha": alpha, "seed": seed}
          fields.update(own)
          if steps is not None:
            fields["steps"] = steps
          fields.update(dict(settings))
          alpha_, seed_ = int(fields["alpha"]), int(fields["seed"])
          run_dir = pathlib.Path(root) / task / name / f"alpha{alpha_}" / f"seed{seed_}"
          if run_dir in seen:
            continue
          seen.add(run_dir)
          runs.append(Run(task, name, alpha_, seed_,
                          tuple((k, _text(v)) for k, v in fields.items()), run_dir))
  return runs


def _text(value) -> str:
  if isinstance(value, bool):
    return "true" if value else "false"
  if isinstance(value, (tuple, list)):
    return "(" + ",".join(_text(v) for v in value) + ("," if len(value) == 1 else "") + ")"
  return str(value)


def parse_setting(item: str) -> tuple[str, str]:
  key, sep, value = item.partition("=")
  if not sep or not key.strip():
    raise UserError(f"setting {item!r}: expected key=value (e.g. ppo.learning_rate=3e-4)")
  return key.strip(), value.strip()


def checkpoint_step(run_dir) -> int | None:
  """The step of the run's latest complete checkpoint, from its file name; None if none."""
  path = checkpoint.latest(pathlib.Path(run_dir) / "checkpoints")
  match = _CHECKPOINT_STEP.search(path.name) if path else None
  return int(match.group(1)) if match else None


def target_steps(run: Run) -> int:
  """The steps the run is asked for: the sweep's setting, else the one it was started with."""
  for key, value in run.settings:
    if key == "steps":
      return int(value)
  stored = pathlib.Path(run.run_dir) / "config.json"
  if stored.is_file():
    return int(json.loads(stored.read_text())["steps"])
  return -1  # Unknown: not finished.


def status(run: Run) -> str:
  """'finished', 'partial' (a checkpoint to resume from) or 'new'."""
  step = checkpoint_step(run.run_dir)
  if step is None:
    return "new"
  target = target_steps(run)
  return "finished" if target >= 0 and step >= target else "partial"


@dataclasses.dataclass
class Outcome:
  run: Run
  result: str          # done | resumed | skipped | failed | stopped
  detail: str = ""
  seconds: float = 0.0

  def line(self) -> str:
    return f"{self.result:8s} {self.run.name}  {self.detail}".rstrip()


def eval_return(run_dir) -> str:
  """The last evaluation return in the run's metrics, as text ('' if none)."""
  path = pathlib.Path(run_dir) / "metrics.csv"
  if not path.is_file():
    return ""
  import csv  # pylint: disable=g-import-not-at-top
  value = ""
  with open(path, newline="") as f:
    for row in csv.DictReader(f):
      value = row.get("eval/episode_return") or value
  return value


def error_line(log_text: str) -> str:
  """The one-line error a launch script printed, else the last line of its output."""
  lines = [line.strip() for line in log_text.splitlines() if line.strip()]
  errors = [line for line in lines if ": error: " in line]
  if errors:
    return errors[-1].split(": error: ", 1)[1]
  return lines[-1] if lines else "no output"


def _as_completed(function, runs, workers: int):
  """function(run) for every run, `workers` at a time, yielded as each ends."""
  with concurrent.futures.ThreadPoolExecutor(workers) as pool:
    for future in concurrent.futures.as_completed([pool.submit(function, r) for r in runs]):
      yield future.result()


class LocalBackend:
  """Runs the commands as child processes of this one, `parallel` at a time."""

  def __init__(self, parallel: int, log_dir):
    self.parallel = parallel
    self.log_dir = pathlib.Path(log_dir)
    self._children: set[subprocess.Popen] = set()
    self._lock = threading.Lock()
    self.stopping = False

  def execute(self, run: Run, command: list[str]) -> tuple[int, str]:
    """(exit status, output) of one run's command, also written to a log file; (None, ...) if
    it was not started."""
    self.log_dir.mkdir(parents=True, exist_ok=True)
    log = self.log_dir / (run.name.replace("/", "_") + ".log")
    with self._lock:  # A stop either comes first, or finds the child to signal.
      if self.stopping:
        return None, "not started"
      out = open(log, "w")  # pylint: disable=consider-using-with
      child = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT,
                               start_new_session=True)  # Ctrl-C reaches the sweep only.
      self._children.add(child)
    try:
      status_ = child.wait()
    finally:
      out.close()
      with self._lock:
        self._children.discard(child)
    return status_, log.read_text(errors="replace")

  def map(self, function, runs):
    return _as_completed(function, runs, self.parallel)

  def stop(self):
    """Asks every running child to checkpoint and exit (SIGTERM, as rlff runs handle it)."""
    with self._lock:
      self.stopping = True
      for child in self._children:
        child.send_signal(signal.SIGTERM)


class _StopFlag:
  """A Ray actor the sweep sets to stop its runs; the run tasks poll it."""

  def __init__(self):
    self.stop = False

  def set(self) -> None:
    self.stop = True

  def get(self) -> bool:
    return self.stop


def _execute(command: list[str], flag) -> tuple[int, str]:
  """One run's command inside a Ray task. Once a second it asks the sweep's stop flag whether to
  stop; if so, the run gets SIGTERM, so it checkpoints before it exits."""
  import tempfile  # pylint: disable=g-import-not-at-top
  import ray  # pylint: disable=g-import-not-at-top
  if ray.get(flag.get.remote()):
    return None, "not started"
  with tempfile.TemporaryFile("w+", errors="replace") as out:
    child = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT,
                             start_new_session=True)
    stopping = False
    while child.poll() is None:
      try:
        child.wait(timeout=1.0)
      except subprocess.TimeoutExpired:
        if not stopping and ray.get(flag.get.remote()):
          child.send_signal(signal.SIGTERM)
          stopping = True
    out.seek(0)
    return child.returncode, out.read()


class RayBackend:
  """One Ray task per run, declaring the CPUs the run's actors use, so Ray spreads a sweep over
  a cluster's nodes. The run directories must be on storage every node sees; each run's output
  comes back to this process and is written to `log_dir` here."""

  def __init__(self, address: str | None, cpus_per_run: int, log_dir):
    from rlff.runtime.ray_runtime import import_ray  # pylint: disable=g-import-not-at-top
    self._ray = import_ray()
    if not self._ray.is_initialized():
      try:
        self._ray.init(address=address or None, include_dashboard=False, log_to_driver=False,
                       configure_logging=False)
      except (ConnectionError, ValueError, RuntimeError) as e:
        raise UserError(f"cannot reach Ray at {address or 'a new local instance'}: "
                        f"{str(e).strip().splitlines()[0]}") from None
    self._task = self._ray.remote(num_cpus=cpus_per_run, max_retries=0)(_execute)
    self._flag = self._ray.remote(num_cpus=0)(_StopFlag).remote()
    self.log_dir = pathlib.Path(log_dir)
    self._lock = threading.Lock()
    self.stopping = False

  def execute(self, run: Run, command: list[str]) -> tuple[int, str]:
    """(exit status, output) of the run's command; (None, ...) if it was not started."""
    with self._lock:
      if self.stopping:
        return None, "not started"
      ref = self._task.remote(command, self._flag)
    try:
      code, output = self._ray.get(ref)
    except self._ray.exceptions.RayError as e:
      code, output = 1, f"{type(e).__name__}: {str(e).strip().splitlines()[0]}"
    if code is None:
      return code, output
    self.log_dir.mkdir(parents=True, exist_ok=True)
    (self.log_dir / (run.name.replace("/", "_") + ".log")).write_text(output)
    return code, output

  def map(self, function, runs):
    """All runs are submitted at once; Ray starts each when its CPUs are free."""
    return _as_completed(function, runs, max(1, len(runs)))

  def stop(self):
    """Running runs checkpoint and exit within a second or so; queued ones do not start."""
    with self._lock:
      self.stopping = True
      self._flag.set.remote()


def run_one(backend, run: Run) -> Outcome:
  state = status(run)
  if state == "finished":
    return Outcome(run, "skipped", f"finished at step {checkpoint_step(run.run_dir)}, "
                                   f"eval return {eval_return(run.run_dir) or '-'}")
  if getattr(backend, "stopping", False):
    return Outcome(run, "stopped", "not started")
  start = time.monotonic()
  code, output = backend.execute(run, run.command(resume=state == "partial"))
  seconds = time.monotonic() - start
  if code is None:
    return Outcome(run, "stopped", "not started")
  if code == 0 and status(run) == "finished":
    result = "resumed" if state == "partial" else "done"
    return Outcome(run, result, f"eval return {eval_return(run.run_dir) or '-'}  "
                                f"{seconds:.0f} s", seconds)
  if code == 0 or getattr(backend, "stopping", False):
    return Outcome(run, "stopped", f"at step {checkpoint_step(run.run_dir) or 0}; "
                                   "run the sweep again to resume", seconds)
  return Outcome(run, "failed", error_line(output), seconds)


def sweep(runs: list[Run], backend, report=print) -> list[Outcome]:
  """Runs every run through `backend`, reporting a line per run as it ends. SIGINT/SIGTERM
  stop the running ones at their next iteration (with a checkpoint) and start no more."""
  previous = {}

  def handle(signum, frame):
    del frame
    report(f"{signal.Signals(signum).name}: stopping the running runs at their next iteration "
           "(with a checkpoint); starting no more")
    backend.stop()

  if threading.current_thread() is threading.main_thread():
    for sig in (signal.SIGINT, signal.SIGTERM):
      previous[sig] = signal.signal(sig, handle)
  outcomes = []
  try:
    for outcome in backend.map(lambda run: run_one(backend, run), runs):
      report(outcome.line())
      outcomes.append(outcome)
  finally:
    for sig, handler in previous.items():
      signal.signal(sig, handler)
  return outcomes


def default_parallel(cpus: int | None = None) -> int:
  """Runs at once: one per two cores (each run's actors and learner share its cores)."""
  return max(1, (cpus or os.cpu_count() or 1) // 2)
