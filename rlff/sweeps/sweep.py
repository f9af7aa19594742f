"""Sweeps: a grid of runs over tasks x methods x alphas x seeds, each a `launch/run.py` process.

A run is a subprocess so that one failing or killed run cannot take the others with it, and so
that a sweep is resumable from what is on disk alone: a run whose latest checkpoint reached its
steps is skipped, one with an earlier checkpoint is resumed (exactly, see rlff.training.train),
and one without a checkpoint starts over. Backends only decide where the commands execute.

A finished run's record (config.json and metrics.csv, `archive`) is small enough to commit and
is all that plotting and comparing read, so a sweep that outlives its machine keeps what it
finished: unpacked under a new root, those runs count as finished and are skipped.

Run directories follow rlff.training.rundirs, with the variant's name in place of the
method's: a variant is a method name or a named set of overrides (rlff.methods.registry.VARIANTS,
e.g. `ppo-dense` = method ppo at alpha 1, or the sweep config's own). Runs that resolve to the
same directory (ppo-dense at every alpha) are run once. Where the launch scripts and configs are
is the caller's to say (`Scripts`): the package never looks for them.
"""

import dataclasses
import json
import os
import pathlib
import re
import sys
import tarfile

from rlff.envs.sparse import MODES
from rlff.envs import check_task, is_gymnasium
from rlff.envs.suite import parse_task
from rlff.errors import UserError
from rlff.training import checkpoint, rundirs
from rlff.training.config import SHORT_KEYS
from rlff.methods.registry import METHODS, VARIANTS, flatten

_CHECKPOINT_STEP = re.compile(r"ckpt-(\d+)\.pt$")


@dataclasses.dataclass(frozen=True)
class Scripts:
  """Where a run's command finds launch/run.py and the domain config files."""
  run: pathlib.Path
  configs: pathlib.Path

  @classmethod
  def in_checkout(cls, root) -> "Scripts":
    root = pathlib.Path(root)
    return cls(root / "launch" / "run.py", root / "configs")

  def config_file(self, task: str) -> pathlib.Path:
    """configs/<domain>.py for a suite task, configs/gym/<name>.py for a Gymnasium one
    (Walker2d-v5 -> walker2d.py); configs/base.py when there is none."""
    if is_gymnasium(task):
      check_task(task)
      domain_file = self.configs / "gym" / f"{task.rsplit('-v', 1)[0].lower()}.py"
    else:
      domain_file = self.configs / f"{parse_task(task)[0]}.py"
    return domain_file if domain_file.exists() else self.configs / "base.py"


@dataclasses.dataclass(frozen=True)
class Run:
  task: str
  variant: str
  alpha: int
  seed: int
  settings: tuple  # ((key, text), ...): every config field this run sets, in order.
  run_dir: pathlib.Path
  scripts: Scripts

  @property
  def name(self) -> str:
    return str(self.run_dir.relative_to(self.run_dir.parents[2]))

  def command(self, resume: bool, python: str = sys.executable) -> list[str]:
    """The `launch/run.py` command line: short keys in the config string, the rest as flags."""
    short = ",".join(f"{k}={v}" for k, v in self.settings if k in SHORT_KEYS)
    longs = [f"--config.{k}={v}" for k, v in self.settings if k not in SHORT_KEYS]
    return [python, str(self.scripts.run),
            f"--config={self.scripts.config_file(self.task)}:{short}", *longs,
            f"--run_dir={self.run_dir}", *(["--resume"] if resume else [])]


def grid(root, scripts: Scripts, tasks, methods, seeds, alphas, steps=None, settings=(),
         variants=None, sparse_modes=(MODES[0],)) -> list[Run]:
  """The runs of a sweep, in order, without duplicates. `settings` apply to every run;
  a variant's own settings win over the grid's alpha, method and sparse mode."""
  variants = {**VARIANTS, **(variants or {})}
  if not (tasks and methods and seeds and alphas):
    raise UserError("a sweep needs at least one task, method, seed and alpha")
  for task in tasks:
    check_task(task)
  for name in methods:
    if name not in METHODS and name not in variants:
      raise UserError(f"unknown method or variant {name!r}; expected one of "
                      f"{', '.join([*METHODS, *variants])}")
  for mode in sparse_modes:
    if mode not in MODES:
      raise UserError(f"unknown sparse mode {mode!r}; expected one of {', '.join(MODES)}")
  runs, seen = [], set()
  for task in tasks:
    for name in methods:
      for mode in sparse_modes:
        for alpha in alphas:
          for seed in seeds:
            fields = _fields(task, name, variants, mode, alpha, seed, steps, settings)
            alpha_, seed_ = int(fields["alpha"]), int(fields["seed"])
            run_dir = rundirs.run_dir(root, task, name, alpha_, seed_,
                                     fields.get("sparse_mode", MODES[0]))
            if run_dir in seen:
              continue
            seen.add(run_dir)
            runs.append(Run(task, name, alpha_, seed_,
                            tuple((k, _text(v)) for k, v in fields.items()), run_dir, scripts))
  return runs


def _fields(task, name, variants, mode, alpha, seed, steps, settings) -> dict:
  """Every config field one run sets: the grid's, then the variant's, then the sweep's.

  A variant's `per_task` holds settings that differ by task (a value measured on each task,
  such as a control's bonus); a task it does not name is refused rather than run on defaults.
  """
  variant = dict(variants.get(name, {"method": name}))
  per_task = variant.pop("per_task", None)
  own = flatten(variant)
  if per_task is not None:
    if task not in per_task:
      raise UserError(f"variant {name!r} has no per_task settings for {task}; it has "
                      f"{', '.join(per_task) or 'none'}")
    own.update(flatten(per_task[task]))
  fields = {"task": task, "method": own.pop("method", name), "alpha": alpha, "seed": seed}
  if mode != MODES[0]:  # The default mode is not written into the command.
    fields["sparse_mode"] = mode
  fields.update(own)
  if steps is not None:
    fields["steps"] = steps
  fields.update(dict(settings))
  return fields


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


def logged_step(run_dir) -> int | None:
  """The last step the run's metrics.csv logged; None without one, or when its last row was
  cut off (a process killed mid-write leaves no newline): such a file is no run's record."""
  path = pathlib.Path(run_dir) / "metrics.csv"
  text = path.read_text() if path.is_file() else ""
  lines = text.splitlines()
  if len(lines) < 2 or not text.endswith("\n"):
    return None
  try:
    return int(lines[-1].split(",", 1)[0])
  except ValueError:
    return None


def reached_step(run_dir) -> int | None:
  """How far the run got: its latest checkpoint's step, else (a record without checkpoints,
  such as an archive's) the last step it logged."""
  step = checkpoint_step(run_dir)
  return step if step is not None else logged_step(run_dir)


def status(run: Run) -> str:
  """'finished', 'partial' (a checkpoint to resume from) or 'new'."""
  target = target_steps(run)
  step = checkpoint_step(run.run_dir)
  if step is None:  # Nothing to resume from; a record alone (an archive's) may be finished.
    logged = logged_step(run.run_dir)
    return "finished" if target >= 0 and logged is not None and logged >= target else "new"
  return "finished" if target >= 0 and step >= target else "partial"


RECORD = ("config.json", "metrics.csv")


def archive(runs, path) -> int:
  """Writes the finished runs' records (RECORD, under their names in the grid) to a .tar.xz at
  `path`, atomically, and returns how many it holds. `tar -xJf <path> -C <root>` restores them."""
  path = pathlib.Path(path)
  if not path.name.endswith(".tar.xz"):
    raise UserError(f"{path}: the archive is a .tar.xz")
  if not path.parent.is_dir():
    raise UserError(f"{path.parent}: no such directory")
  finished = [run for run in runs if status(run) == "finished"]
  temporary = path.with_name(f".{path.name}.tmp")
  try:
    with tarfile.open(temporary, "w:xz") as tar:
      for run in finished:
        for name in RECORD:
          tar.add(run.run_dir / name, arcname=f"{run.name}/{name}")
    os.replace(temporary, path)
  except OSError as e:
    temporary.unlink(missing_ok=True)
    raise UserError(f"{path}: cannot write the archive ({e.strerror or e})") from None
  return len(finished)


@dataclasses.dataclass
class Outcome:
  run: Run
  result: str          # done | resumed | skipped | failed | stopped
  detail: str = ""
  seconds: float = 0.0

  def line(self) -> str:
    return f"{self.result:8s} {self.run.name}  {self.detail}".rstrip()


def eval_return(run_dir, last: int = 5) -> str:
  """'<last evaluation>  final <mean of the last `last`>' from the run's metrics ('' if none)."""
  found = rundirs.evaluations(run_dir)
  if not found:
    return ""
  return f"{found[-1][1]:.1f}  final {rundirs.final_return(run_dir, last):.1f}"


def error_line(log_text: str) -> str:
  """The one-line error a launch script printed, else the last line of its output."""
  lines = [line.strip() for line in log_text.splitlines() if line.strip()]
  errors = [line for line in lines if ": error: " in line]
  if errors:
    return errors[-1].split(": error: ", 1)[1]
  return lines[-1] if lines else "no output"


