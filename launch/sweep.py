"""Run a grid of runs: tasks x methods x alphas x seeds, resumable.

  python launch/sweep.py --sweep=configs/sweeps/fig1.py --root=runs/fig1
  python launch/sweep.py --tasks=walker-walk --methods=ppo,rlff --seeds=0,1,2 --alphas=10
  python launch/sweep.py ... --set=ppo.entropy_coef=0.01     # a setting for every run

Run it again after an interruption: finished runs are skipped, interrupted ones resume from
their checkpoints. Each run's output goes to <root>/logs/; one line per run is printed as it
ends. Ctrl-C stops the running runs at their next iteration, with a checkpoint.

  python launch/sweep.py ... --archive=results/runs/<name>.tar.xz     # the finished runs' record
  tar -xJf results/runs/<name>.tar.xz -C <root>                      # on another machine

The archive holds each finished run's config.json and metrics.csv (≈ 25 kB a run): what
plot.py reads, and what the sweep needs to skip the run, so a sweep carries on elsewhere.
"""

import _bootstrap  # noqa: F401  (puts the checkout on sys.path first)

import os
import sys

from absl import flags

from rlff.training import cli
from rlff.sweeps import sweep, backends
from rlff.files import check_path

_SWEEP = cli.define_config("sweep", str(_bootstrap.ROOT / "configs/sweeps/default.py"),
                           "Sweep config: the grid (tasks, methods, seeds, alphas, steps, "
                           "settings, variants).")
_ROOT = flags.DEFINE_string("root", "runs/sweep", "Where the run directories go.")
_TASKS = flags.DEFINE_list("tasks", None,
                           "Tasks, e.g. walker-walk,cheetah-run (default: the sweep's).")
_METHODS = flags.DEFINE_list("methods", None, "Methods or variants, e.g. ppo-dense,ppo,rlff.")
_SEEDS = flags.DEFINE_list("seeds", None, "Seeds, e.g. 0,1,2.")
_ALPHAS = flags.DEFINE_list("alphas", None, "Sparsities, e.g. 5,10,15,20.")
_STEPS = flags.DEFINE_integer("steps", None, "Environment steps per run (default: the sweep's).")
_SET = flags.DEFINE_multi_string("set", [], "key=value config setting for every run, e.g. "
                                 "ppo.learning_rate=3e-4 (repeatable).")
_PARALLEL = flags.DEFINE_integer("parallel", backends.default_parallel(),
                                 "Local backend: runs at once (default: one per two cores). "
                                 "Ray runs as many as the cluster's CPUs allow.")
_ACTORS = flags.DEFINE_integer("actors_per_run", None, "Actor processes per run, and on Ray the "
                               "CPUs each run asks for (default: the cores divided among "
                               "--parallel runs).")
_BACKEND = flags.DEFINE_enum("backend", "local", ["local", "ray"],
                             "local: child processes here; ray: one Ray task per run.")
_ADDRESS = flags.DEFINE_string("address", None, "Ray: cluster address (e.g. auto); default starts "
                               "a local Ray instance.")
_SPARSE_MODES = flags.DEFINE_list("sparse_modes", None, "Sparse modes, e.g. accumulate,sample "
                                  "(default: the sweep's).")
_DRY_RUN = flags.DEFINE_bool("dry_run", False, "List the runs and their state; run nothing.")
_ARCHIVE = flags.DEFINE_string("archive", None, "Write the grid's finished runs (config.json and "
                               "metrics.csv each) to this .tar.xz; run nothing.")


def _ints(name, values):
  try:
    return [int(v) for v in values]
  except ValueError:
    cli.fail(f"--{name} takes integers, got {','.join(values)}")


def main(argv):
  if len(argv) > 1:
    cli.fail(f"unexpected arguments: {' '.join(argv[1:])}")
  if _PARALLEL.value < 1 or (_ACTORS.value is not None and _ACTORS.value < 1):
    cli.fail("--parallel and --actors_per_run must be >= 1")
  c = cli.config_value(_SWEEP)
  check_path(_ROOT.value, "--root")
  if _ARCHIVE.value:
    check_path(_ARCHIVE.value, "--archive")
  actors = _ACTORS.value or max(1, (os.cpu_count() or 1) // _PARALLEL.value)
  settings = [sweep.parse_setting(s) for s in (*c.settings, *_SET.value)]
  settings.insert(0, ("runtime.num_actors", actors))
  runs = sweep.grid(
      _ROOT.value, sweep.Scripts.in_checkout(_bootstrap.ROOT),
      tasks=_TASKS.value or list(c.tasks),
      methods=_METHODS.value or list(c.methods),
      seeds=_ints("seeds", _SEEDS.value) if _SEEDS.value else list(c.seeds),
      alphas=_ints("alphas", _ALPHAS.value) if _ALPHAS.value else list(c.alphas),
      steps=_STEPS.value or c.steps, settings=settings,
      variants={k: v.to_dict() for k, v in c.variants.items()},
      sparse_modes=_SPARSE_MODES.value or list(c.sparse_modes))
  if _ARCHIVE.value:
    count = sweep.archive(runs, _ARCHIVE.value)
    print(f"{_ARCHIVE.value}: {count} finished runs of {len(runs)}")
    return
  if _DRY_RUN.value:
    for run in runs:
      print(f"{sweep.status(run):8s} {run.name}  {' '.join(run.command(resume=False)[1:])}")
    return
  if _BACKEND.value == "ray":  # A run's learner waits while its actors step: one CPU each.
    backend = backends.RayBackend(_ADDRESS.value, cpus_per_run=actors,
                                        log_dir=f"{_ROOT.value}/logs")
  else:
    backend = backends.LocalBackend(_PARALLEL.value, f"{_ROOT.value}/logs")
  print(f"{len(runs)} runs, {_PARALLEL.value if _BACKEND.value == 'local' else 'ray'} at once, "
        f"under {_ROOT.value}", flush=True)
  outcomes = backends.sweep(runs, backend, report=lambda line: print(line, flush=True))
  counts = {}
  for outcome in outcomes:
    counts[outcome.result] = counts.get(outcome.result, 0) + 1
  print("sweep: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())), flush=True)
  if counts.get("failed") or counts.get("stopped"):
    sys.exit(1)


if __name__ == "__main__":
  cli.run(main)
