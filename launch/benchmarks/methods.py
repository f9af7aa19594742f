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
                 every ratio.

Every method trains with the same PPO settings (--set applies to all), on the task's reward at
the config's alpha; a variant brings its own settings, as a sweep gives them.
"""

import csv
import functools
import pathlib
import tempfile

import numpy as np

from benchmarks.report import emit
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


def _steady(run_dir) -> dict:
  """Medians over the iterations but the first (start-up) and the last (it evaluates)."""
  with open(pathlib.Path(run_dir) / "metrics.csv", newline="") as f:
    rows = list(csv.DictReader(f))[1:-1]
  median = lambda key: float(np.median([float(r[key]) for r in rows if r.get(key)] or [0.0]))
  return {"sps": median("perf/sps"), "learner_seconds": median("perf/learner_seconds"),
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
        costs[name].append(_steady(run_dir))
  reference = [cost["sps"] for cost in costs["ppo"]]
  for name in chosen:
    ratios = [cost["sps"] / ppo for cost, ppo in zip(costs[name], reference)]
    median = functools.partial(_median, costs[name])
    emit(name="method_cost", task=config.task, alpha=config.alpha, method=name, rounds=rounds,
         sps=round(median("sps"), 1), ratio_to_ppo=round(float(np.median(ratios)), 3),
         ratio_min=round(min(ratios), 3), ratio_max=round(max(ratios), 3),
         learner_seconds_per_iteration=round(median("learner_seconds"), 4),
         **{key: round(median(key), 4) for key in costs[name][0]
            if key not in ("sps", "learner_seconds")})
