"""Golden metrics: a short fixed-seed run of every method writes the metrics it wrote before.

Each method of the registry (and its named variants, such as ppo-dense) trains eight iterations
of walker-walk (an episode ends in each environment) with one in-process actor, evaluates once
at the end, and its metrics.csv — every column but the timing ones — is compared with
golden/<name>.csv. A change that alters what is learned shows up here; when it is meant to,
regenerate the files and say why in the commit:

  RLFF_UPDATE_GOLDEN=1 python -m pytest tests/experiments/test_golden.py -k rlff

Each run is a subprocess with the numerical libraries held to one code path each
(golden_run.PINNED), so the files hold on any x86-64 processor with AVX2, Intel or AMD, not
only on the one that wrote them; they also hold only for the physics of constraints.txt's
versions (a MuJoCo release moves the numbers in their last digits), which `.ci/run` and the
README's installs use.
"""

import csv
import os
import pathlib
import subprocess

import mujoco
import numpy as np
from absl.testing import absltest, parameterized

from rlff.methods import registry
from tests.experiments.golden_run import PINNED, command
from tests.helpers import ROOT, tiny_config

GOLDEN = pathlib.Path(__file__).resolve().parent / "golden"
# name -> config fields: every method of the registry at alpha 5, and every named variant (at
# alpha 5 unless it sets its own).
RUNS = {**{name: {"method": name, "alpha": 5} for name in registry.METHODS},
        **{name: {"alpha": 5, **registry.variant_fields(name)} for name in registry.VARIANTS}}


def golden_config(fields):
  return tiny_config(**{"task": "walker-walk", "runtime.num_actors": 1, "ppo.num_envs": 2,
                        "ppo.unroll_length": 128, "steps": 2 * 128 * 8, "eval.every_steps": 0,
                        "eval.episodes": 1, "checkpoint.every_steps": 0, "seed": 7, **fields})


def run_pinned(name: str, out: str, learning_rate_scale: float = 1.0, environment=None,
               cpu=None) -> list:
  """The golden run of `name` in a pinned subprocess (on top of `environment`, under an
  emulated `cpu` if one is named); its rows."""
  argv, pinned = command(name, out, learning_rate_scale, environment, cpu)
  subprocess.run(argv, cwd=ROOT, env=pinned, check=True, capture_output=True)
  with open(out, newline="") as f:
    return list(csv.DictReader(f))


def read_golden(name: str) -> list:
  with open(GOLDEN / f"{name}.csv", newline="") as f:
    return list(csv.DictReader(f))


def first_difference(got: list, want: list) -> str | None:
  """Where `got` first departs from `want` (None if every golden column matches)."""
  if len(got) != len(want):
    return f"{len(got)} rows, the file has {len(want)}"
  for row, (a, b) in enumerate(zip(got, want)):
    for key in sorted(b):  # Columns may be added; the golden ones must match.
      if a.get(key) != b[key]:
        return f"row {row} column {key}: {b[key]} (file) vs {a.get(key)}"
  return None


class GoldenTest(parameterized.TestCase):

  @parameterized.named_parameters((name.replace("-", "_"), name) for name in RUNS)
  def test_metrics_unchanged(self, name):
    out = os.path.join(self.create_tempdir().full_path, f"{name}.csv")
    got = run_pinned(name, out)
    if os.environ.get("RLFF_UPDATE_GOLDEN"):
      (GOLDEN / f"{name}.csv").write_text(pathlib.Path(out).read_text())
    difference = first_difference(got, read_golden(name))
    self.assertIsNone(difference, f"{name} {difference} (MuJoCo {mujoco.__version__}, numpy "
                      f"{np.__version__}; the files hold for constraints.txt's versions)")

  def test_another_processor_gives_the_same_metrics(self):
    """The machine's own choice of code paths does not reach the run: set the same variables
    to other paths (an older processor's, MKL's AVX2), as another CPU would choose them."""
    older = {**os.environ, "ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "AVX2",
             "OPENBLAS_CORETYPE": "Nehalem", "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4"}
    out = os.path.join(self.create_tempdir().full_path, "ppo.csv")
    self.assertIsNone(first_difference(run_pinned("ppo", out, environment=older),
                                       read_golden("ppo")))

  def test_a_small_change_to_learning_fails_the_files(self):
    """The learning rate x 1.01 must not pass: the files catch a change that alters learning."""
    out = os.path.join(self.create_tempdir().full_path, "ppo.csv")
    self.assertIsNotNone(first_difference(run_pinned("ppo", out, learning_rate_scale=1.01),
                                          read_golden("ppo")))


class EmulatedCommandTest(absltest.TestCase):

  def test_the_emulated_run_is_pinned_and_finds_its_packages(self):
    argv, environment = command("ppo", "out.csv", cpu="EPYC-Rome")
    self.assertEqual(argv[:3], ["qemu-x86_64", "-cpu", "EPYC-Rome"])
    self.assertEqual(argv[-4:], ["tests.experiments.golden_run", "ppo", "out.csv", "1.0"])
    self.assertLessEqual(PINNED.items(), environment.items())
    self.assertIn(os.path.dirname(absltest.__file__).rsplit(os.sep, 2)[0],
                  environment["PYTHONPATH"].split(os.pathsep))


if __name__ == "__main__":
  absltest.main()
