"""What each method costs beside PPO, measured in one run:

  method_cost    for every method and variant named (`--methods=all`: every one the registry
                 declares), training steps/s on the task, its ratio to PPO's measured first in
                 the same run (`ratio_to_ppo`), and the learner's seconds per iteration split
                 into the method's relabelling (D's update, its part, its auxiliary critic), PPO's
                 epochs and the method's own loss after them (rlff.training.metrics'
                 LEARNER_SPLIT, medians over the steady iterations). With --repeats=R, R
                 rounds of PPO and every method, each ratio to its own round's PPO, the
                 medians reported with the ratios' range: one 25-iteration run of PPO swings
                 by about 20% on a shared machine, which a single reference passes on to
                 every ratio. `own_share` is the method's own work (its relabelling and its
                 loss after PPO's epochs) over the whole iteration, and `ratio_without_own` =
                 1 - own_share what the run's speed over PPO's would be with that work free:
                 both parts timed in the same iterations, so it does not swing with a PPO
                 reference measured apart.
  method_cost_recorded   the same figures (but the ratio to a PPO of the same run) read from
                 finished runs' records (--from_runs): a sweep's runs, in the layout they ran
                 in, by task and arm, the medians over their runs with the range.

Every method trains with the same PPO settings (--set applies to all), on the task's reward at
the config's alpha; a variant brings its own settings, as a sweep gives them.
"""

import csv
import functools
import json
import pathlib
import tempfile

import numpy as np

from benchmarks.report import emit
from rlff.errors import UserError
from rlff.methods import registry
from rlff.training.metrics import LEARNER_SPLIT
from rlff.training.train import train


def names(requested: list[str]) -> list[str]:
  """PPO first (the reference), then each requested method or variant once; `all`: every one."""
  every = [*registry.METHODS, *registry.VARIANTS]
  chosen = every if requested == ["all"] else requested
  unknown = [n for n in chosen if n not in every]
  if unknown:
    raise ValueError(f"unknown method or variant {unknown}; expected some of {', '.join(every)}")
  return ["ppo", *[n for n in chosen if n != "ppo"]]


OWN = ("perf/relabel_seconds", "perf/method_loss_seconds")  # D, its part, V_aux; the own loss.


def _records(run_dir) -> list[dict]:
  with open(pathlib.Path(run_dir) / "metrics.csv", newline="") as f:
    return list(csv.DictReader(f))


def _steady(every: list[dict], rows: slice = slice(1, -1)) -> dict:
  """Medians of a run's records (`_records`) over the iterations but the first (start-up)
  and the last (it evaluates), or over `rows`. An iteration's own share: its method's seconds
  over the iteration's seconds (its steps at its steps/s)."""
  steps = np.diff([int(r["step"]) for r in every])
  per_iteration = float(np.median(steps)) if len(steps) else 0.0
  rows = [r for r in every[rows] if r.get("perf/sps") and r.get(OWN[0])]
  median = lambda key: float(np.median([float(r[key]) for r in rows if r.get(key)] or [0.0]))
  share = [sum(float(r[k] or 0) for k in OWN) * float(r["perf/sps"]) / per_iteration
           for r in rows] if per_iteration else []
  return {"sps": median("perf/sps"), "learner_seconds": median("perf/learner_seconds"),
          "own_share": float(np.median(share)) if share else 0.0,
          **{key.split("/")[1]: median(key) for key in LEARNER_SPLIT}}


def _median(costs: list[dict], key: str) -> float:
  return float(np.median([cost[key] for cost in costs]))


def method_costs(make_config, requested: list[str], rounds: int = 1) -> None:
  """Trains each method with `make_config(fields)` (the base config with a method's or a
  variant's fields set), `rounds` times over: each round PPO first, then every method in turn,
  so a method's ratio is to the PPO of its own round, and a machine that drifts in speed moves
  both. Prints each method's line: its medians over the rounds (the ratio's of the per-round
  ratios) and the spread of its ratio."""
  chosen = names(requested)
  costs = {name: [] for name in chosen}
  for _ in range(rounds):
    for name in chosen:
      fields = registry.variant_fields(name) if name in registry.VARIANTS else {"method": name}
      config = make_config(fields)
      with tempfile.TemporaryDirectory() as run_dir:
        train(config, run_dir, tensorboard=False)
        costs[name].append(_steady(_records(run_dir)))
  reference = [cost["sps"] for cost in costs["ppo"]]
  for name in chosen:
    ratios = [cost["sps"] / ppo for cost, ppo in zip(costs[name], reference)]
    median = functools.partial(_median, costs[name])
    emit(name="method_cost", task=config.task, alpha=config.alpha, method=name, rounds=rounds,
         sps=round(median("sps"), 1), ratio_to_ppo=round(float(np.median(ratios)), 3),
         ratio_min=round(min(ratios), 3), ratio_max=round(max(ratios), 3),
         ratio_without_own=round(1 - median("own_share"), 3),
         learner_seconds_per_iteration=round(median("learner_seconds"), 4),
         **{key: round(median(key), 4) for key in costs[name][0]
            if key not in ("sps", "learner_seconds")})


def recorded_costs(run_dirs, fraction: float = 0.5) -> None:
  """Prints, by task and arm (the run directory's parent), the figures of finished runs'
  records over the last `fraction` of each run's iterations (SIL's replay and the windows
  fill in the first part, so its cost grows before it settles): the medians over the arm's
  runs with their range. Runs that ran beside each other share the machine as a sweep does,
  so steps/s compare only within one sweep; the own share is each run's own."""
  by_arm: dict[tuple[str, str], list[dict]] = {}
  for run_dir in run_dirs:
    records = _records(run_dir)
    if not records or not {"perf/sps", *OWN} <= set(records[0]):
      continue  # Its runtime did not time the method's part (records before the split).
    start = max(1, int(len(records) * (1 - fraction)))
    task = json.loads((pathlib.Path(run_dir) / "config.json").read_text())["task"]
    by_arm.setdefault((task, pathlib.Path(run_dir).parent.name), []).append(
        _steady(records, slice(start, -1)))
  if not by_arm:
    raise UserError("no run there logged perf/sps and the method's own seconds "
                    f"({', '.join(OWN)})")
  for (task, arm), costs in sorted(by_arm.items()):
    median = functools.partial(_median, costs)
    without = [1 - cost["own_share"] for cost in costs]
    emit(name="method_cost_recorded", task=task, arm=arm, runs=len(costs),
         sps=round(median("sps"), 1), sps_min=round(min(c["sps"] for c in costs), 1),
         sps_max=round(max(c["sps"] for c in costs), 1),
         ratio_without_own=round(float(np.median(without)), 3),
         ratio_without_own_min=round(min(without), 3),
         ratio_without_own_max=round(max(without), 3),
         learner_seconds_per_iteration=round(median("learner_seconds"), 4),
         **{key: round(median(key), 4) for key in costs[0]
            if key not in ("sps", "learner_seconds", "own_share")})
