"""Run directories: where a run's files go, and reading them back (its resolved config and the
agent of a checkpoint).

One layout for single runs and sweeps: <root>/<task>/<name>-alpha<alpha>[-<sparse mode>]/seed<k>,
where <name> is the method or the sweep's variant and the sparse mode appears when it is not the
default, so two settings never share a directory.
"""

import csv
import json
import os
import pathlib
import re
import time

import ml_collections

from rlff.envs.sparse import MODES
from rlff.errors import UserError
from rlff.training import checkpoint
from rlff.training.stored import with_added_fields

BEST = "best.pt"


def run_dir(root, task: str, name: str, alpha: int, seed: int,
            sparse_mode: str = MODES[0]) -> pathlib.Path:
  mode = "" if sparse_mode == MODES[0] else f"-{sparse_mode}"
  return pathlib.Path(root) / task / f"{name}-alpha{alpha}{mode}" / f"seed{seed}"


def arm_of(run_dir) -> str | None:
  """'rlff-shared' of <task>/rlff-shared-alpha10/seed3, 'rlff (sample)' of ...-alpha10-sample:
  the sweep's name of a run's setting, or None for a directory outside the layout."""
  match = re.fullmatch(r"(.+)-alpha\d+(?:-(" + "|".join(MODES) + r"))?",
                       pathlib.Path(run_dir).parent.name)
  if match is None:
    return None
  name, mode = match.groups()
  return f"{name} ({mode})" if mode else name


def default_run_dir(config, root="runs") -> pathlib.Path:
  """A registered variant names the directory (rlff-relative-alpha1000), else the method."""
  return run_dir(root, config.task, config.variant or config.method, config.alpha, config.seed,
                 config.sparse_mode)


LOCK = ".lock"


class Lock:
  """An advisory lock on a run directory, held by the process that runs in it and released on
  any exit (the kernel drops it when the process dies, SIGKILL included). The file holds the
  holder's pid, so a second process can say who has it."""

  def __init__(self, run_dir):
    self.path = pathlib.Path(run_dir) / LOCK
    self._file = None

  def acquire(self) -> "Lock":
    import fcntl
    if self._file is not None:
      return self
    f = open(self.path, "a+")
    try:
      fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
      f.seek(0)
      holder = f.read().strip() or "unknown"
      f.close()
      raise UserError(f"{self.path.parent} is in use by another run (pid {holder}); wait for "
                      "it to end or pick another --run_dir") from None
    try:
      f.seek(0)
      f.truncate()
      f.write(f"{os.getpid()}\n")
      f.flush()
    except OSError:
      f.close()  # Drops the lock with the file: a failed write must not hold it.
      raise
    self._file = f
    return self

  def release(self) -> None:
    if self._file is not None:
      self._file.close()  # Closing drops the lock.
      self._file = None


def move_aside(run_dir) -> pathlib.Path:
  """Renames a run directory out of the way (for a deliberate fresh start); returns where."""
  run_dir = pathlib.Path(run_dir)
  stamp = time.strftime("%Y%m%d-%H%M%S")
  target = run_dir.with_name(f"{run_dir.name}.moved-{stamp}")
  run_dir.rename(target)
  return target


def evaluations(run_dir) -> list[tuple[int, float]]:
  """(step, eval/episode_return) of every evaluation in the run's metrics.csv, in order."""
  path = pathlib.Path(run_dir) / "metrics.csv"
  if not path.is_file():
    return []
  with open(path, newline="") as f:
    return [(int(row["step"]), float(row["eval/episode_return"])) for row in csv.DictReader(f)
            if row.get("eval/episode_return")]


def final_return(run_dir, last: int) -> float | None:
  """The run's final return: the mean of its last `last` evaluations (None before any)."""
  values = [value for _, value in evaluations(run_dir)[-last:]]
  return sum(values) / len(values) if values else None


def load_config(run_dir) -> ml_collections.ConfigDict:
  path = pathlib.Path(run_dir) / "config.json"
  if not path.is_file():
    raise UserError(f"{run_dir} is not a run directory (no config.json)")
  try:
    return ml_collections.ConfigDict(with_added_fields(json.loads(path.read_text())))
  except json.JSONDecodeError as e:
    raise UserError(f"{path}: not valid JSON ({e})") from None


def checkpoint_path(run_dir, which: str = "best") -> pathlib.Path:
  """`best` (highest evaluation so far, falling back to latest), `latest`, or a file path."""
  ckpt_dir = pathlib.Path(run_dir) / "checkpoints"
  if which == "best" and (ckpt_dir / BEST).is_file():
    return ckpt_dir / BEST
  if which in ("best", "latest"):
    path = checkpoint.latest(ckpt_dir)
    if path is None:
      raise UserError(f"{run_dir} has no checkpoint")
    return path
  path = pathlib.Path(which)
  if not path.is_file():
    raise UserError(f"no checkpoint file {which}")
  return path


def load_agent(run_dir, which: str = "best"):
  """(agent, config, info): the agent with its normalizer, and where it came from."""
  from rlff.training.build import env_specs, make_agent
  config = load_config(run_dir)
  path = checkpoint_path(run_dir, which)
  state = checkpoint.load(path)
  agent_state = state["agent"] if "agent" in state else state.get("learner", {}).get("agent")
  if agent_state is None:
    raise UserError(f"{path}: no agent in this checkpoint")
  agent = make_agent(config, *env_specs(config.task))
  try:
    agent.load_state_dict(agent_state)
  except RuntimeError as e:
    raise UserError(f"{path}: does not match the run's network config "
                    f"({str(e).splitlines()[0]})") from None
  step = state.get("step", state.get("progress", {}).get("step"))
  return agent, config, {"checkpoint": str(path), "step": int(step) if step is not None else None,
                         "eval_return": state.get("eval_return")}
