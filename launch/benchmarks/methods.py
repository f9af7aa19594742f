"""What each method costs beside PPO, measured in one run:

  method_cost    for every method and variant named (`--methods=all`: every one the registry
                 declares), training steps/s on the task, its ratio to PPO's measured first in
                 the same run (`ratio_to_ppo`), and the learner's seconds per iteration split
                 into the method's relabelling (D's update, its part, its auxiliary critic), PPO's
                 epochs and the method's own loss after them (rlff.training.metrics'
                 LEARNER_SPLIT, medians over the steady iterations).

Every method trains with the same PPO settings (--set applies to all), on the task's reward at
the config's alpha; a variant brings its own settings, as a sweep gives them.
"""

import csv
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


def method_costs(make_config, requested: list[str]) -> None:
  """Trains each method with `make_config(fields)` (the base config with a method's or a
  variant's fields set) and prints its line."""
  reference = None
  for name in names(requested):
    fields = registry.variant_fields(name) if name in registry.VARIANTS else {"method": name}
    config = make_config(fields)
    with tempfile.TemporaryDirectory() as run_dir:
      train(config, run_dir, tensorboard=False)
      cost = _steady(run_dir)
    reference = reference or cost["sps"]
    emit(name="method_cost", task=config.task, alpha=config.alpha, method=name,
         sps=round(cost["sps"], 1), ratio_to_ppo=round(cost["sps"] / reference, 3),
         learner_seconds_per_iteration=round(cost["learner_seconds"], 4),
         **{key: round(value, 4) for key, value in cost.items()
            if key not in ("sps", "learner_seconds")})
