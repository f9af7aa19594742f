"""launch/benchmarks/methods.py: a method's own share of an iteration, read from a run's
records."""

import csv
import json
import pathlib
import sys
from unittest import mock

from absl.testing import absltest

from rlff.errors import UserError

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "launch"))
from benchmarks import methods as bench_methods  # noqa: E402  (after the path it needs)


def _run(directory, task, sps, own, update, iterations=10):
  """A run's records: `iterations` of 4,096 steps at `sps`, the method's own seconds split
  between its relabelling and its loss after PPO's epochs."""
  directory.mkdir(parents=True)
  (directory / "config.json").write_text(json.dumps({"task": task}))
  with open(directory / "metrics.csv", "w", newline="") as f:
    writer = csv.DictWriter(f, ["step", "perf/sps", "perf/learner_seconds",
                                "perf/relabel_seconds", "perf/method_loss_seconds",
                                "perf/update_seconds"])
    writer.writeheader()
    for i in range(iterations):
      writer.writerow({"step": 4096 * (i + 1), "perf/sps": sps, "perf/learner_seconds":
                       own + update, "perf/relabel_seconds": own / 2,
                       "perf/method_loss_seconds": own / 2, "perf/update_seconds": update})


class RecordedCostTest(absltest.TestCase):

  def test_the_own_share_is_the_methods_seconds_over_the_iterations(self):
    root = pathlib.Path(self.create_tempdir().full_path)
    # 4,096 steps at 20,480 steps/s: 0.2 s an iteration, 0.05 of it the method's own.
    _run(root / "cheetah-run/m-end/seed0", "cheetah-run", 20480, 0.05, 0.1)
    _run(root / "cheetah-run/m-end/seed1", "cheetah-run", 20480, 0.1, 0.1)
    _run(root / "cheetah-run/ppo-end/seed0", "cheetah-run", 40960, 0.0, 0.08)
    emitted = []
    with mock.patch.object(bench_methods, "emit", lambda **line: emitted.append(line)):
      bench_methods.recorded_costs(sorted(p.parent for p in root.rglob("config.json")))
    by_arm = {line["arm"]: line for line in emitted}
    self.assertEqual(set(by_arm), {"m-end", "ppo-end"})
    m = by_arm["m-end"]
    self.assertEqual((m["runs"], m["ratio_without_own_min"], m["ratio_without_own_max"]),
                     (2, 0.5, 0.75))
    self.assertAlmostEqual(m["update_seconds"], 0.1)
    self.assertEqual(by_arm["ppo-end"]["ratio_without_own"], 1.0)

  def test_records_without_the_timing_columns_are_left_out_or_refused(self):
    root = pathlib.Path(self.create_tempdir().full_path)
    old = root / "walker-walk/ppo/seed0"
    old.mkdir(parents=True)
    (old / "config.json").write_text(json.dumps({"task": "walker-walk"}))
    (old / "metrics.csv").write_text("step,eval/episode_return\n4096,1.0\n")
    with self.assertRaisesRegex(UserError, "no run there logged perf/sps"):
      bench_methods.recorded_costs([old])
    _run(root / "walker-walk/m/seed0", "walker-walk", 20480, 0.05, 0.1)
    emitted = []
    with mock.patch.object(bench_methods, "emit", lambda **line: emitted.append(line)):
      bench_methods.recorded_costs([old, root / "walker-walk/m/seed0"])
    self.assertEqual([(line["arm"], line["runs"]) for line in emitted], [("m", 1)])


if __name__ == "__main__":
  absltest.main()
