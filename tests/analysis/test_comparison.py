"""rlff.analysis.comparison, and launch/plot.py's --compare and --diagnostics,
on synthetic run directories whose answers are known by hand."""

import csv
import json
import pathlib

import numpy as np
from absl.testing import absltest

from rlff.errors import UserError
from rlff.analysis import comparison, plotting
from tests.analysis.test_plotting import plot


def make_run(root, task, method, seed, finals, disc_accuracy=None):
  """A run with evaluations `finals` at steps 1000, 2000, ...; disc/accuracy_policy, if given,
  logged on ten rows as 0.0, 0.1, ..., 0.9 plus `disc_accuracy`."""
  run_dir = pathlib.Path(root) / task / f"{method}-alpha10" / f"seed{seed}"
  run_dir.mkdir(parents=True)
  (run_dir / "config.json").write_text(json.dumps(
      {"task": task, "method": method, "alpha": 10, "seed": seed, "steps": 1000 * len(finals)}))
  with open(run_dir / "metrics.csv", "w", newline="") as f:
    writer = csv.writer(f)
    writer.writerow(["step", "disc/accuracy_policy", "eval/episode_return"])
    for i in range(10):
      accuracy = "" if disc_accuracy is None else i / 10 + disc_accuracy
      writer.writerow([100 * i, accuracy, ""])
    for i, value in enumerate(finals):
      writer.writerow([1000 * (i + 1), "", value])
  return run_dir


def synthetic(root):
  """rlff ends above ppo on every seed of walker-walk, and level on cheetah-run."""
  for seed in range(3):
    make_run(root, "walker-walk", "ppo", seed, [0.0, 10.0 + seed])
    make_run(root, "walker-walk", "rlff", seed, [0.0, 100.0 + seed], disc_accuracy=0.05)
    make_run(root, "cheetah-run", "ppo", seed, [0.0, 50.0])
    make_run(root, "cheetah-run", "rlff", seed, [0.0, 50.0], disc_accuracy=0.0)


class CompareTest(absltest.TestCase):

  def grouped(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    return plotting.group([plotting.load_curve(d) for d in plotting.find_runs([root])], "arm")

  def test_per_task_and_over_tasks(self):
    rows = comparison.compare(comparison.finals_of(self.grouped(), evaluations=1),
                              [("rlff", "ppo")], reps=200)
    by_task = {r["task"]: r for r in rows}
    self.assertEqual(set(by_task), {"walker-walk", "cheetah-run", "over 2 tasks"})
    self.assertEqual(by_task["walker-walk"]["poi"][0], 1.0)
    self.assertEqual(by_task["cheetah-run"]["poi"], (0.5, 0.5, 0.5))  # Identical: a tie.
    self.assertAlmostEqual(by_task["over 2 tasks"]["poi"][0], 0.75)
    self.assertAlmostEqual(by_task["walker-walk"]["iqm_x"][0], 101.0)
    self.assertEqual(by_task["walker-walk"]["seeds"], "3/3")
    table = comparison.compare_markdown(rows)
    self.assertIn("| rlff | ppo | walker-walk | 3/3 | 1.00 [1.00, 1.00] | 101.0 [", table)

  def test_bad_pairs_are_one_line(self):
    for text in ("rlff", "rlff:", ":ppo", "a:b:c"):
      with self.assertRaisesRegex(UserError, "is not X:Y"):
        comparison.parse_pairs([text])
    with self.assertRaisesRegex(UserError, "no task has runs of both rlff and gail"):
      comparison.compare(comparison.finals_of(self.grouped(), 1), [("rlff", "gail")], reps=10)


class StoredFinalsTest(absltest.TestCase):

  def table(self, text):
    path = pathlib.Path(self.create_tempdir().full_path, "t.csv")
    path.write_text(text)
    return path

  def test_a_table_gives_back_each_seeds_final_return(self):
    path = self.table("task,label,seeds,finals\nHopper-v5,ppo,3,50:1.5 51:2.0 52:-3.25\n")
    finals = comparison.read_finals([path])
    np.testing.assert_array_equal(finals["Hopper-v5"]["ppo"], [1.5, 2.0, -3.25])

  def test_bad_tables_are_one_line(self):
    cases = {"task,label\nHopper-v5,ppo\n": "not a table of plot.py",
             "task,label,finals\nHopper-v5,ppo,50:1 51\n": "are not seed:value pairs",
             "task,label,finals\nHopper-v5,ppo,50:1\nHopper-v5,ppo,50:2\n": "appears twice"}
    for text, message in cases.items():
      with self.assertRaisesRegex(UserError, message):
        comparison.read_finals([self.table(text)])
    with self.assertRaisesRegex(UserError, "cannot read"):
      comparison.read_finals(["/nonexistent/t.csv"])

  def test_a_task_and_label_in_two_sources_is_refused(self):
    one = {"walker-walk": {"ppo": np.zeros(3)}}
    merged = comparison.merge_finals(one, {"walker-walk": {"rlff": np.ones(3)}})
    self.assertEqual(set(merged["walker-walk"]), {"ppo", "rlff"})
    with self.assertRaisesRegex(UserError, "both in the runs and in a table"):
      comparison.merge_finals(one, {"walker-walk": {"ppo": np.ones(3)}})


class DiagnosticsTest(absltest.TestCase):

  def test_late_mean_and_arms_that_never_log(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    grouped = plotting.group([plotting.load_curve(d) for d in plotting.find_runs([root])], "arm")
    rows = {(r["task"], r["label"]): r
            for r in comparison.diagnostics(grouped, ["disc/accuracy_policy"], fraction=0.2)}
    # The last two of 0.05, 0.15, ..., 0.95: 0.85 and 0.95.
    self.assertAlmostEqual(rows["walker-walk", "rlff"]["disc/accuracy_policy"], 0.9)
    self.assertTrue(np.isnan(rows["walker-walk", "ppo"]["disc/accuracy_policy"]))
    table = comparison.diagnostics_markdown(list(rows.values()), ["disc/accuracy_policy"], 0.2)
    self.assertIn("| walker-walk | rlff | 3 | 0.9 |", table)
    self.assertIn("| walker-walk | ppo | 3 | — |", table)


class PlotCommandTest(absltest.TestCase):

  def test_compare_and_diagnostics_tables_on_disk(self):
    root, out = self.create_tempdir().full_path, self.create_tempdir().full_path
    synthetic(root)
    result = plot(f"--runs={root}", f"--out={out}", "--name=t", "--reps=200", "--group_by=arm",
                  "--final_evaluations=1", "--compare=rlff:ppo",
                  "--diagnostics=disc/accuracy_policy", "--diagnostics_fraction=0.2")
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertIn("| rlff | ppo | over 2 tasks |  | 0.75 [",
                  pathlib.Path(out, "t_compare.md").read_text())
    self.assertIn("| walker-walk | rlff | 3 | 0.9 |",
                  pathlib.Path(out, "t_diagnostics.md").read_text())

  def test_a_table_from_before_joins_the_comparison(self):
    root, out = self.create_tempdir().full_path, self.create_tempdir().full_path
    synthetic(root)
    first = plot(f"--runs={root}", f"--out={out}", "--name=first", "--reps=200",
                 "--group_by=arm", "--final_evaluations=1", "--labels=ppo")
    self.assertEqual(first.returncode, 0, first.stderr)
    later = plot(f"--runs={root}", f"--out={out}", "--name=later", "--reps=200",
                 "--group_by=arm", "--final_evaluations=1", "--labels=rlff",
                 f"--finals={out}/first.csv", "--compare=rlff:ppo")
    self.assertEqual(later.returncode, 0, later.stderr)
    self.assertIn("| rlff | ppo | over 2 tasks |  | 0.75 [",
                  pathlib.Path(out, "later_compare.md").read_text())
    only = plot(f"--finals={out}/first.csv,{out}/later.csv", f"--out={out}/new", "--name=only",
                "--reps=200", "--compare=rlff:ppo")  # An --out that does not exist yet.
    self.assertEqual(only.returncode, 0, only.stderr)
    self.assertIn("| rlff | ppo | walker-walk | 3/3 | 1.00 [",
                  pathlib.Path(out, "new", "only_compare.md").read_text())
    self.assertFalse(pathlib.Path(out, "new", "only.png").exists())
    on_a_file = plot(f"--finals={out}/first.csv,{out}/later.csv", f"--out={out}/first.csv",
                     "--name=only", "--compare=rlff:ppo")
    self.assertNotEqual(on_a_file.returncode, 0)
    self.assertEqual(on_a_file.stderr.strip().splitlines(), [
        f"plot.py: error: --out={out}/first.csv is a file, not a directory"], on_a_file.stderr)
    both = plot(f"--runs={root}", f"--out={out}", "--name=both", "--group_by=arm",
                f"--finals={out}/first.csv", "--compare=rlff:ppo")
    self.assertNotEqual(both.returncode, 0)
    self.assertIn("both in the runs and in a table", both.stderr)
    self.assertFalse(pathlib.Path(out, "both.png").exists())

  def test_a_bad_pair_is_one_line_before_any_figure(self):
    root, out = self.create_tempdir().full_path, self.create_tempdir().full_path
    synthetic(root)
    result = plot(f"--runs={root}", f"--out={out}", "--compare=rlff")
    self.assertNotEqual(result.returncode, 0)
    self.assertEqual(len(result.stderr.strip().splitlines()), 1, result.stderr)
    self.assertIn("is not X:Y", result.stderr)
    self.assertEqual(list(pathlib.Path(out).iterdir()), [])


class GapsTest(absltest.TestCase):

  def finals(self):
    four = lambda value: np.full(4, value)
    return {"walker-walk": {"rel-end": four(60.0), "ppo-end": four(10.0), "dense": four(110.0)},
            "hopper": {"rel-s50": four(100.0), "ppo-s50": four(0.0), "dense": four(100.0)},
            "cheetah-run": {"rel-end": four(60.0), "ppo-end": four(50.0), "dense": four(50.0)}}

  def test_per_setting_and_the_mean_over_a_names_settings(self):
    triples = comparison.parse_gaps(["rel=rel-end:ppo-end:dense", "rel=rel-s50:ppo-s50:dense"])
    rows = comparison.gaps(self.finals(), triples, reps=200)
    by_task = {(r["arm"], r["task"]): r for r in rows}
    self.assertEqual(by_task["rel-end", "walker-walk"]["share"], (0.5, 0.5, 0.5))
    self.assertEqual(by_task["rel-s50", "hopper"]["share"][0], 1.0)
    self.assertIsNone(by_task["rel-end", "cheetah-run"]["share"])  # No gap there.
    self.assertEqual(by_task["rel", "mean over 2 settings"]["mean"], 0.75)
    table = comparison.gaps_markdown(rows)
    self.assertIn("| rel-end | ppo-end | dense | cheetah-run | 4/4/4 | no gap", table)
    self.assertIn("| rel |  |  | mean over 2 settings |  | 0.75 |", table)

  def test_bad_triples_are_one_line(self):
    for text in ("a:b", "a:b:c:d", "=a:b:c", "a::c"):
      with self.assertRaisesRegex(UserError, "is not \\[NAME=\\]ARM:SPARSE:DENSE"):
        comparison.parse_gaps([text])
    self.assertEqual(comparison.parse_gaps(["a:b:c"]), [("a", "a", "b", "c")])
    with self.assertRaisesRegex(UserError, "no task has runs of all of x, ppo-end and dense"):
      comparison.gaps(self.finals(), [("x", "x", "ppo-end", "dense")])

  def test_the_gaps_table_on_disk(self):
    root, out = self.create_tempdir().full_path, self.create_tempdir().full_path
    synthetic(root)
    for seed in range(3):
      make_run(root, "walker-walk", "ppo-dense", seed, [0.0, 200.0 + seed])
    result = plot(f"--runs={root}", f"--out={out}", "--name=t", "--reps=200", "--group_by=arm",
                  "--final_evaluations=1", "--gaps=rlff:ppo:ppo-dense")
    self.assertEqual(result.returncode, 0, result.stderr)
    # (101 - 11) / (201 - 11): an IQM of three seeds trims none, so each is their mean.
    self.assertIn("| rlff | ppo | ppo-dense | walker-walk | 3/3/3 | 0.47 [",
                  pathlib.Path(out, "t_gaps.md").read_text())


if __name__ == "__main__":
  absltest.main()
