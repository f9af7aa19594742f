"""Where a run continues from: its newest checkpoint that loads, after the checks that keep a
new start from overwriting a run and a resume from changing what the run learns."""

import pathlib

from absl import logging

from rlff.errors import UserError
from rlff.training import checkpoint, rundirs


# Fields a resumed run may change: the length, where its actors run (every runtime gives the
# same samples for the same seed; another number of actors, the same to float rounding), the
# layout rule (it only fills fields left unset, which a resume takes from the record), and how
# often it evaluates before the stretch its final return is measured on (evaluation runs on
# environments of its own: it changes nothing the run learns), and the name of the variant its
# settings came from (a name; the settings themselves are compared).
RESUMABLE_CHANGES = ("steps", "variant", "runtime.kind", "runtime.num_actors", "runtime.address",
                     "runtime.max_restarts", "runtime.actor_timeout_s", "runtime.layout",
                     "eval.early_every_steps", "runtime.connect_timeout_s")


# Of those, the ones whose change makes the rest of the run differ from an uninterrupted run's:
# the learning rate anneals over the run's length (steps), another number of actors batches the
# policy's arithmetic otherwise (float rounding), and the evaluation schedule writes other rows.
# The others are exact (the same samples on every runtime: tests/runtime/; a name; waits).
INEXACT_CHANGES = ("steps", "runtime.num_actors", "eval.early_every_steps")
# What config.json keeps of a run's resumes beside its config (never a difference itself).
RESUMED_CHANGES = "resumed_changes"


def _value(config: dict, path: str):
  for name in path.split("."):
    config = config.get(name, {}) if isinstance(config, dict) else {}
  return None if config == {} else config


def inexact_changes(old: dict, new: dict, iteration: int) -> list[dict]:
  """The INEXACT_CHANGES a resume makes, each {field, old, new, iteration}: what config.json
  records (under RESUMED_CHANGES) and the resume warns of."""
  return [{"field": path, "old": _value(old, path), "new": _value(new, path),
           "iteration": iteration}
          for path in INEXACT_CHANGES if _value(old, path) != _value(new, path)]


def record_inexact_changes(run_dir: pathlib.Path, config_json: dict, iteration: int) -> None:
  """What this resume changes that makes it inexact, warned of once each and added to the
  run's earlier ones in `config_json` (which the run then writes); a resume that changes
  nothing of the kind leaves config.json as it was."""
  stored = rundirs.load_config(run_dir).to_dict()
  changes = inexact_changes(stored, config_json, iteration)
  for c in changes:
    logging.warning("resume: %s changes from %r to %r at iteration %d: the figures will differ "
                    "from an uninterrupted run's in their last digits (recorded in config.json, "
                    "%s)", c["field"], c["old"], c["new"], c["iteration"], RESUMED_CHANGES)
  recorded = stored.get(RESUMED_CHANGES, []) + changes
  if recorded:
    config_json[RESUMED_CHANGES] = recorded


def config_differences(old: dict, new: dict, prefix="") -> list[str]:
  diffs = []
  for key in sorted((set(old) | set(new)) - {RESUMED_CHANGES}):
    a, b = old.get(key), new.get(key)
    if f"{prefix}{key}" in RESUMABLE_CHANGES:
      continue
    if isinstance(a, dict) and isinstance(b, dict):
      diffs += config_differences(a, b, f"{prefix}{key}.")
    elif a != b:
      diffs.append(f"{prefix}{key}: {a!r} -> {b!r}")
  return diffs


def _has_rows(run_dir: pathlib.Path) -> bool:
  path = run_dir / "metrics.csv"
  return path.is_file() and len(path.read_text().splitlines()) > 1


def _whole(ckpt_dir: pathlib.Path, found: pathlib.Path) -> pathlib.Path:
  """`found` if it passes its checksum and loads; else the newest older checkpoint that does
  (the damaged one is renamed `<name>.damaged`, kept for a look but out of the rotation); a
  one-line refusal, with nothing on disk changed, when none does."""
  try:
    checkpoint.load(found)
    return found
  except UserError as e:
    problem = str(e)
  fallback = checkpoint.newest_loadable(ckpt_dir, before=found)
  if fallback is None:
    raise UserError(f"{problem}, and no earlier checkpoint in {ckpt_dir} passes; nothing was "
                    "changed (start over on purpose with --restart)")
  found.rename(found.with_name(found.name + ".damaged"))
  logging.warning("%s; resuming from %s, the newest checkpoint that passes (the damaged file is "
                  "kept as %s.damaged)", problem, fallback.name, found.name)
  return fallback


def checkpoint_to_resume(run_dir: pathlib.Path, config_json: dict, resume: bool):
  """The checkpoint a run continues from (None: it starts at step 0), after the checks that
  keep a new start from overwriting a run and a resume from changing what it learns."""
  ckpt_dir = run_dir / "checkpoints"
  found = checkpoint.latest(ckpt_dir)
  if found is None and checkpoint.dangling(ckpt_dir):  # A checkpoint was written once.
    found = checkpoint.newest_loadable(ckpt_dir)
    if found is None:
      raise UserError(f"{run_dir} holds a run's results but checkpoints/latest names a missing "
                      "file and no checkpoint loads; start over on purpose with --restart "
                      "(moves the old directory aside) or pick another --run_dir")
    if resume:
      logging.warning("checkpoints/latest names a missing file; resuming from %s, the newest "
                      "checkpoint that loads", found.name)
  if found is not None and not resume:
    raise UserError(f"{run_dir} already holds a run; pass --resume to continue it, --restart "
                    "to start over (the old directory is moved aside), or pick another --run_dir")
  if resume and found is None:
    what = "only metrics of a run that died before its first checkpoint" if _has_rows(
        run_dir) else "no run"
    raise UserError(f"--resume: {run_dir} holds {what}, no checkpoint to continue from; run "
                    "without --resume to start it")
  if resume and (run_dir / "config.json").exists():
    differences = config_differences(rundirs.load_config(run_dir).to_dict(), config_json)
    if differences:
      raise UserError(f"cannot resume {run_dir} with a different config "
                      f"({'; '.join(differences)}); "
                      f"only {', '.join(RESUMABLE_CHANGES)} may change")
  if found is not None:  # Resuming: from a checkpoint that is whole.
    found = _whole(ckpt_dir, found)
  return found
