"""Sweep backends: where a sweep's run commands execute (child processes here, or Ray tasks on
a cluster), and the loop that runs a grid through one, reporting a line per run."""

import concurrent.futures
import os
import pathlib
import signal
import subprocess
import threading
import time

from rlff.sweeps.sweep import (Outcome, Run, checkpoint_step, error_line, eval_return,
                                    reached_step, status)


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
      out = open(log, "w")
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
  import tempfile
  import ray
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
    from rlff.runtime import ray_runtime
    self._ray = ray_runtime.import_ray()
    ray_runtime.connect(address or "")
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
    return Outcome(run, "skipped", f"finished at step {reached_step(run.run_dir)}, "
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
