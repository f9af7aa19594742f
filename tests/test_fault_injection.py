"""Every file operation of a run and of its resume fails once, in turn (launch/faults/): the
program ends with one line or finishes as if nothing failed, what was on disk stays whole,
and the same command once the fault is lifted writes the uninterrupted run's metrics exactly.

The points are found by running the program with the file functions wrapped, so a file
operation added later is covered here without being listed. Each point fails with one of the
six errors a machine gives, in turn; `python launch/inject_faults.py` fails every point with
every one of them and prints the table (BUILD_NOTES).
"""

import pathlib
import sys

from absl import logging
from absl.testing import absltest

from tests.helpers import tiny_config

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "launch"))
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


if __name__ == "__main__":
  absltest.main()
