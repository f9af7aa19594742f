"""The launch scripts besides a run, with each of their file operations failing in turn: a sweep
(running a run, and writing its archive), collect_demos, make_failures and plot.

A case calls its script's main in this process, its flags parsed as the script parses them, on
files made for it in a scratch directory (the world): a finished tiny run, a demonstration set,
and the outputs of an earlier call that this one is told to replace. The checks are RunCase's:

  one line   the script exits with one `<script>: error: ...` line (or finishes as if nothing
             had failed), never a traceback;
  whole      every file that was there is as it was, except the outputs, and each output is as
             it was or as the uninterrupted call writes it, never half of either;
  resume     the same command once the fault is lifted writes the uninterrupted call's outputs.

A script defines its absl flags as it loads, and two scripts share flag names, so a process
holds one script's case: launch/faults/child.py runs one in a process of its own.
"""

import contextlib
import io
import pathlib
import runpy
import shutil
import sys
import tarfile
import tempfile

import numpy as np
from absl import flags

from faults import injector, programs
from rlff.data import demos
from rlff.training import cli
from rlff.training.train import train
from tests.helpers import small_set, tiny_config

LAUNCH = pathlib.Path(__file__).resolve().parents[1]
# A sweep's runs: tiny, eager, in one process; the grid sets task, method, alpha, seed, steps.
TINY = ("ppo.num_envs=2", "ppo.unroll_length=32", "ppo.num_minibatches=2", "ppo.epochs=2",
        "runtime.kind=inprocess", "runtime.compiled_update=false", "eval.every_steps=0",
        "eval.episodes=1", "checkpoint.every_steps=128")
GRID = ("--tasks=cartpole-balance", "--methods=ppo", "--alphas=1")


def _key(path: pathlib.Path):
  """What a file holds, by kind: arrays for .npz and members for archives (their zip and tar
  headers carry the time they were written), rows without timing columns for metrics.csv."""
  if path.suffix == ".npz":
    with np.load(path) as data:
      return {k: data[k].tolist() for k in sorted(data.files)}
  if path.name.endswith(".tar.xz"):
    with tarfile.open(path) as tar:
      return {m.name: tar.extractfile(m).read() for m in tar.getmembers() if m.isfile()}
  if path.name == "metrics.csv":
    return programs.metrics(path.parent)
  return path.read_bytes()


def _snapshot(world: pathlib.Path, ignore) -> dict:
  return {str(p.relative_to(world)): _key(p) for p in sorted(world.rglob("*"))
          if p.is_file() and not any(p.match(pattern) for pattern in ignore)}


class ScriptCase:
  """`script` called with `argv` (paths under the world written `{w}`); `outputs` are the files
  it writes, `scratch` the patterns of files it may leave whose content is not compared (a
  sweep's logs, a run's checkpoints), `make_world(world, invoke)` lays down what is there
  before (`invoke(argv)` calls the script, as for the outputs of an earlier call)."""

  def __init__(self, name, script, argv, outputs, make_world, scratch=()):
    self.name, self.outputs, self.scratch = name, set(outputs), tuple(scratch)
    self.world = pathlib.Path(tempfile.mkdtemp(prefix=f"faults-{name}-"))
    self.argv = [a.replace("{w}", str(self.world)) for a in argv]
    self.main = runpy.run_path(str(LAUNCH / script), run_name="fault_case")["main"]
    self.script = script
    self.pristine = self.world.with_name(self.world.name + "-pristine")
    make_world(self.world, self.invoke)
    shutil.copytree(self.world, self.pristine)
    self.before = _snapshot(self.world, self.scratch)
    code, text = self.invoke()
    if code:
      raise RuntimeError(f"{script} {' '.join(self.argv)} failed unfaulted: {text}")
    self.reference = {k: v for k, v in _snapshot(self.world, self.scratch).items()
                      if k in self.outputs}
    missing = self.outputs - set(self.reference)
    if missing:
      raise RuntimeError(f"{script} wrote no {', '.join(sorted(missing))}")

  def close(self):
    shutil.rmtree(self.world, ignore_errors=True)
    shutil.rmtree(self.pristine, ignore_errors=True)

  def reset(self):
    shutil.rmtree(self.world)
    shutil.copytree(self.pristine, self.world)

  def invoke(self, argv=None) -> tuple[int, str]:
    """(exit status, what it printed to stderr), as `python launch/<script> <argv>` would end
    but for a traceback, which propagates."""
    flags.FLAGS.unparse_flags()
    sys.argv[:] = [self.script, *(argv or self.argv)]  # Its name starts its one line.
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
      try:
        cli.guarded(self.main)(cli.parse_flags(list(sys.argv)))
        code = 0
      except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    return code, stderr.getvalue()

  def points(self) -> dict:
    self.reset()
    return injector.record(lambda: self.invoke())

  def check(self, point, calls: int, code: int) -> dict:
    self.reset()
    ended = {}
    error, fired = injector.inject(lambda: ended.update(zip(("code", "text"), self.invoke())),
                                   point, calls, code)
    if error is not None:
      verdict = f"traceback: {type(error).__name__}: {error}"
    elif ended["code"] == 0:
      verdict = "completed"
    else:
      lines = [line for line in ended["text"].splitlines() if line.strip()]
      one = len(lines) == 1 and ": error: " in lines[0]
      verdict = (f"one line: {lines[0]}" if one
                 else f"traceback: exit {ended['code']} with {len(lines)} lines on stderr")
    whole = self._whole()
    status, text = self.invoke()
    resumed = ("ok" if status == 0 and self._outputs() == self.reference
               else f"differs (exit {status}: {text.strip()[-120:]})")
    return {"fired": fired, "ended": verdict, "whole": whole, "resumed": resumed}

  def _outputs(self) -> dict:
    return {k: v for k, v in _snapshot(self.world, self.scratch).items() if k in self.outputs}

  def _whole(self) -> str:
    after = _snapshot(self.world, self.scratch)
    for name, content in self.before.items():
      if name not in after:
        return f"{name} is gone"
      if content != after[name] and not (name in self.outputs
                                          and after[name] == self.reference[name]):
        return f"{name} changed"
    for name in set(after) - set(self.before):
      if name not in self.outputs:
        return f"{name} left behind"
      if after[name] != self.reference[name]:
        return f"{name} is half written"
    return "ok"


def _finished_run(path: pathlib.Path, **overrides):
  train(tiny_config(**{"ppo.num_envs": 2, "runtime.num_actors": 1, "steps": 256,
                       "eval.every_steps": 128, "eval.episodes": 1,
                       "checkpoint.every_steps": 128, **overrides}), path, tensorboard=False)


def _demo_world(world: pathlib.Path, earlier: str):
  demos.save(world / "demos.npz", small_set(episodes=1))
  (world / "out").mkdir()
  shutil.copy(world / "demos.npz", world / "out" / earlier)  # The file --force replaces.


def collect_demos() -> ScriptCase:
  def world_of(world, invoke):
    _finished_run(world / "run")
    _demo_world(world, "demos.npz")
  return ScriptCase("collect_demos", "collect_demos.py",
                    ["--run_dir={w}/run", "--episodes=1", "--out={w}/out/demos.npz", "--force"],
                    ["out/demos.npz"], world_of)


def make_failures() -> ScriptCase:
  return ScriptCase("make_failures", "make_failures.py",
                    ["--kind=random_actions", "--demos={w}/demos.npz",
                     "--out={w}/out/failures.npz", "--force"],
                    ["out/failures.npz"], lambda world, invoke: _demo_world(world, "failures.npz"))


def plot() -> ScriptCase:
  outputs = [f"figures/curves.{suffix}" for suffix in ("png", "pdf", "md", "csv")]

  def world_of(world, invoke):
    for seed in (0, 1):
      _finished_run(world / "runs" / f"seed{seed}", seed=seed)
    invoke([f"--runs={world}/runs", f"--out={world}/figures", "--name=curves", "--reps=100",
            "--title=earlier"])  # The figures an earlier call wrote there.
  return ScriptCase("plot", "plot.py", ["--runs={w}/runs", "--out={w}/figures", "--name=curves",
                                        "--reps=100"], outputs, world_of)


def sweep_archive() -> ScriptCase:
  def world_of(world, invoke):
    for seed in (0, 1):
      _finished_run(world / "root" / "cartpole-balance" / "ppo-alpha1" / f"seed{seed}", seed=seed)
    with tarfile.open(world / "runs.tar.xz", "w:xz") as tar:  # An archive written before.
      tar.add(world / "root" / "cartpole-balance" / "ppo-alpha1" / "seed0" / "config.json",
              arcname="earlier/config.json")
  return ScriptCase("sweep_archive", "sweep.py",
                    ["--root={w}/root", *GRID, "--seeds=0,1", "--steps=256",
                     "--archive={w}/runs.tar.xz"], ["runs.tar.xz"], world_of)


def sweep_run() -> ScriptCase:
  """A sweep of two runs, one finished before; the other runs as a child process, whose own
  file operations are the run's (RunCase) and are not faulted here."""
  new = "root/cartpole-balance/ppo-alpha1/seed1"

  def world_of(world, invoke):
    _finished_run(world / "root" / "cartpole-balance" / "ppo-alpha1" / "seed0",
                  **{"runtime.kind": "inprocess"})
  return ScriptCase("sweep_run", "sweep.py",
                    ["--root={w}/root", *GRID, "--seeds=0,1", "--steps=256", "--parallel=1",
                     "--actors_per_run=1", *(f"--set={s}" for s in TINY)],
                    [f"{new}/metrics.csv"], world_of,
                    scratch=("logs/*", f"{new}/config.json", f"{new}/checkpoints/*",
                             f"{new}/.lock", f"{new}/events.*"))


CASES = {"collect_demos": collect_demos, "make_failures": make_failures, "plot": plot,
         "sweep_archive": sweep_archive, "sweep_run": sweep_run}
