"""Golden metrics: a short fixed-seed run of every method writes the metrics it wrote before.

Each method (and the ppo-dense variant) trains eight iterations of walker-walk (an episode ends in each environment) with one
in-process actor, evaluates once at the end, and its metrics.csv — every column but the timing
ones — is compared with tests/golden/<name>.csv. A change that alters what is learned shows up
here; when it is meant to, regenerate the files and say why in the commit:

  RLFF_UPDATE_GOLDEN=1 python -m pytest tests/experiments/test_golden.py -k rlff

The files hold for the physics of constraints.txt's versions (a MuJoCo release moves the
numbers in their last digits), which `.ci/run` and the README's install commands use.

History: written before the layout refactor, which left every file unchanged; rlff, pofd and
gail were rewritten when the discriminator moved to executed actions and rlff's advantage to
its auxiliary critic (ppo and ppo-dense unchanged).
"""

import csv
import os
import pathlib

import mujoco
import numpy as np
from absl.testing import absltest, parameterized

from rlff.experiments.train import train
from tests.helpers import read_metrics, tiny_config

GOLDEN = pathlib.Path(__file__).resolve().parent / "golden"
RUNS = {  # name -> config fields
    "ppo": {"method": "ppo", "alpha": 5},
    "ppo-dense": {"method": "ppo", "alpha": 1},
    "rlff": {"method": "rlff", "alpha": 5},
    "pofd": {"method": "pofd", "alpha": 5},
    "gail": {"method": "gail", "alpha": 5},
}


def golden_config(fields):
  return tiny_config(**{"task": "walker-walk", "runtime.num_actors": 1, "ppo.num_envs": 2,
                        "ppo.unroll_length": 128, "steps": 2 * 128 * 8, "eval.every_steps": 0,
                        "eval.episodes": 1, "checkpoint.every_steps": 0, "seed": 7, **fields})


class GoldenTest(parameterized.TestCase):

  @parameterized.named_parameters((name.replace("-", "_"), name) for name in RUNS)
  def test_metrics_unchanged(self, name):
    run_dir = self.create_tempdir().full_path
    train(golden_config(RUNS[name]), run_dir, tensorboard=False)
    got = read_metrics(run_dir)
    path = GOLDEN / f"{name}.csv"
    if os.environ.get("RLFF_UPDATE_GOLDEN"):
      with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, list(got[0]))
        writer.writeheader()
        writer.writerows(got)
    with open(path, newline="") as f:
      want = list(csv.DictReader(f))
    self.assertLen(got, len(want))
    for row, (a, b) in enumerate(zip(got, want)):
      for key in sorted(set(a) | set(b)):  # Columns may be added; the golden ones must match.
        if key in b:
          self.assertEqual(a.get(key), b[key],
                           f"{name} row {row} column {key} (with MuJoCo {mujoco.__version__}, "
                           f"numpy {np.__version__}; the files hold for constraints.txt's)")


if __name__ == "__main__":
  absltest.main()
