"""Every file operation of a run and of its resume fails once, in turn (launch/faults/): the
program ends with one line or finishes as if nothing failed, what was on disk stays whole,
and the same command once the fault is lifted writes the uninterrupted run's metrics exactly.

The points are found by running the program with the file functions wrapped, so a file
operation added later is covered here without being listed. Each point fails with one of the
six errors a machine gives, in turn; `python launch/inject_faults.py` fails every point with
every one of them and prints the table (BUILD_NOTES).
"""

import errno
import json
import pathlib
import subprocess
import sys

from absl import logging
from absl.testing import absltest

from tests.helpers import tiny_config

LAUNCH = pathlib.Path(__file__).resolve().parents[1] / "launch"
sys.path.insert(0, str(LAUNCH))
from faults import injector, programs  # noqa: E402  (after the path it needs)


def config():
  """Four iterations of 64 steps, a checkpoint every two, one evaluation at the end."""
  return tiny_config(**{"ppo.num_envs": 2, "runtime.num_actors": 1, "steps": 256,
                        "eval.every_steps": 0, "eval.episodes": 1,
                        "checkpoint.every_steps": 128})


class FaultInjectionTest(absltest.TestCase):

  def check_every_point(self, case, skip=()):
    points = {p: n for p, n in case.points().items() if p not in skip}
    self.assertNotEmpty(points)
    for i, (point, calls) in enumerate(sorted(points.items())):
      code = injector.ERRNOS[i % len(injector.ERRNOS)]
      result = case.check(point, calls, code)
      with self.subTest(point=point, code=code):
        self.assertTrue(result["fired"], result)
        self.assertFalse(result["ended"].startswith("traceback"), result)
        self.assertEqual(result["whole"], "ok", result)
        self.assertEqual(result["resumed"], "ok", result)
    return points

  def test_every_point_of_a_run_and_of_its_resume(self):
    logging.set_verbosity(logging.ERROR)  # Each point's one line, not its progress lines.
    run = self.check_every_point(programs.RunCase(config()))
    # A run writes its metrics, checkpoints and latest; it opens its lock and its task.
    operations = {operation for operation, _ in run}
    self.assertContainsSubset({"open", "write", "fsync", "replace", "unlink"}, operations)
    resumed = self.check_every_point(programs.RunCase(config(), resumed=True, stop_step=128),
                                     skip=run)
    # Only a resume reads a checkpoint back and cuts metrics.csv to it.
    self.assertNotEmpty(resumed)


class ScriptFaults(absltest.TestCase):
  """collect_demos, make_failures, plot and a sweep's archive, each point failing once with one
  of the errors in turn, each script in a process of its own (launch/faults/child.py). A sweep
  that runs a run costs a child run a call and is in launch/inject_faults.py's table only.
  One class a script, so that the suite's workers share them."""

  def check_script(self, name):
    names = ",".join(errno.errorcode[c] for c in injector.ERRNOS)
    child = subprocess.run([sys.executable, str(LAUNCH / "faults" / "child.py"), name, names,
                            "rotate"], capture_output=True, text=True, timeout=600)
    self.assertEqual(child.returncode, 0, child.stderr[-2000:])
    points = [json.loads(line) for line in child.stdout.splitlines()]
    self.assertNotEmpty(points)
    for point in points:
      for code, result in point["cells"].items():
        with self.subTest(point=(point["operation"], point["where"]), code=code):
          self.assertTrue(result["fired"], result)
          self.assertFalse(result["ended"].startswith("traceback"), result)
          self.assertEqual(result["whole"], "ok", result)
          self.assertEqual(result["resumed"], "ok", result)
    return {(p["operation"], p["where"].split(":")[0]) for p in points}


class CollectDemosFaultsTest(ScriptFaults):

  def test_collect_demos(self):
    # It reads the run's checkpoint and writes its set under a temporary name first.
    self.assertContainsSubset({("open", "rlff/training/checkpoint.py"),
                               ("replace", "rlff/files.py")}, self.check_script("collect_demos"))


class MakeFailuresFaultsTest(ScriptFaults):

  def test_make_failures(self):
    self.assertIn(("write", "rlff/files.py"), self.check_script("make_failures"))


class PlotFaultsTest(ScriptFaults):

  def test_plot(self):
    # The figures and tables, each written whole beside the ones an earlier call left.
    self.assertIn(("replace", "rlff/files.py"), self.check_script("plot"))


class SweepArchiveFaultsTest(ScriptFaults):

  def test_sweep_archive(self):
    self.assertIn(("replace", "rlff/sweeps/sweep.py"), self.check_script("sweep_archive"))


if __name__ == "__main__":
  absltest.main()
