"""Golden metrics: a short fixed-seed run of every method writes the metrics it wrote before.

Each method of the registry (and its named variants, such as ppo-dense) trains eight iterations
of walker-walk (an episode ends in each environment) with one in-process actor, evaluates once
at the end, and its metrics.csv — every column but the timing ones — is compared with
golden/<name>.csv. A change that alters what is learned shows up here; when it is meant to,
regenerate the files named (as the registry names them, hyphens and all; `all` for every one)
and say why in the commit:

  RLFF_UPDATE_GOLDEN=rlff,rlff-plus python -m pytest tests/training/test_golden.py

A name that is not a registered method or variant fails the command, so a misspelt one cannot
pass by writing nothing.

Each run is a subprocess with the numerical libraries held to one code path each
(golden_run.PINNED), so the files hold on any x86-64 processor with AVX2, Intel or AMD, not
only on the one that wrote them; they also hold only for the physics of constraints.txt's
versions (a MuJoCo release moves the numbers in their last digits), which `.ci/run` and the
README's installs use.
"""

import os
import pathlib

import mujoco
import numpy as np
from absl.testing import absltest, parameterized

from tests.training.golden_run import (GOLDEN, PINNED, RUNS, command, first_difference,
                                          read_golden, run_pinned)


def to_update() -> set[str]:
  """The runs RLFF_UPDATE_GOLDEN names ("all": every one)."""
  names = {n.strip() for n in os.environ.get("RLFF_UPDATE_GOLDEN", "").split(",") if n.strip()}
  return set(RUNS) if names == {"all"} else names


class GoldenTest(parameterized.TestCase):

  def test_the_runs_to_update_are_registered(self):
    unknown = sorted(to_update() - set(RUNS))
    self.assertEqual(unknown, [], f"RLFF_UPDATE_GOLDEN names no golden run {unknown}; the runs "
                     f"are {', '.join(RUNS)} (or all)")

  @parameterized.named_parameters((name.replace("-", "_"), name) for name in RUNS)
  def test_metrics_unchanged(self, name):
    out = os.path.join(self.create_tempdir().full_path, f"{name}.csv")
    got = run_pinned(name, out)
    if name in to_update():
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
    self.assertEqual(argv[-4:], ["tests.training.golden_run", "ppo", "out.csv", "1.0"])
    self.assertLessEqual(PINNED.items(), environment.items())
    self.assertIn(os.path.dirname(absltest.__file__).rsplit(os.sep, 2)[0],
                  environment["PYTHONPATH"].split(os.pathsep))


if __name__ == "__main__":
  absltest.main()
