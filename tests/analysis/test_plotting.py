"""launch/plot.py and rlff.plotting on synthetic run directories with known values."""

import csv
import json
import os
import pathlib
import subprocess
import sys
from unittest import mock

import numpy as np
import scipy.stats
from absl.testing import absltest

from rlff.analysis import plotting

ROOT = pathlib.Path(__file__).resolve().parents[2]
FINALS = [100.0, 200.0, 300.0, 400.0, 1000.0]   # mean 400, std 353.553, se 158.114, IQM 300.


def make_run(root, task, method, alpha, seed, steps, returns, **config):
  run_dir = pathlib.Path(root) / task / method / f"alpha{alpha}" / f"seed{seed}"
  run_dir.mkdir(parents=True)
  (run_dir / "config.json").write_text(json.dumps(
      {"task": task, "method": method, "alpha": alpha, "seed": seed, **config}))
  with open(run_dir / "metrics.csv", "w", newline="") as f:
    writer = csv.writer(f)
    writer.writerow(["step", "loss/policy", "eval/episode_return"])
    for step, value in zip(steps, returns):
      writer.writerow([step - 1, 0.1, ""])  # Rows without an evaluation are skipped.
      writer.writerow([step, 0.1, value])
  return run_dir


def synthetic(root):
  """walker-walk: ppo with FINALS, rlff flat 50; cheetah-run: ppo dense; rlff at two alphas."""
  for seed, final in enumerate(FINALS):
    make_run(root, "walker-walk", "ppo", 10, seed, [1000, 2000, 3000], [0.0, final / 2, final])
    make_run(root, "walker-walk", "rlff", 10, seed, [1000, 2000, 3000], [50.0, 50.0, 50.0])
    make_run(root, "cheetah-run", "ppo", 1, seed, [1000, 2000, 3000], [1.0, 2.0, 3.0 + seed])
    make_run(root, "cheetah-run", "rlff", 5, seed, [1000, 2000, 3000], [10.0, 20.0, 30.0])


class StatisticsTest(absltest.TestCase):

  def test_bands(self):
    b = plotting.bands(np.array(FINALS)[:, None])
    self.assertAlmostEqual(b["mean"][0], 400.0)
    self.assertAlmostEqual(b["std"][0], 353.5533906, places=5)
    self.assertAlmostEqual(b["se"][0], 353.5533906 / np.sqrt(5), places=5)
    self.assertEqual(plotting.bands(np.array([[3.0, 4.0]]))["std"].tolist(), [0.0, 0.0])

  def test_iqm_and_its_interval(self):
    iqm, low, high = plotting.iqm_interval(np.array(FINALS), reps=2000)
    self.assertAlmostEqual(iqm, 300.0)
    self.assertAlmostEqual(iqm, scipy.stats.trim_mean(FINALS, 0.25))
    self.assertLess(low, iqm)
    self.assertGreater(high, iqm)
    self.assertBetween(low, 100.0, 300.0)
    self.assertBetween(high, 300.0, 1000.0)
    # Reproducible, and the global numpy generator is left as it was.
    state = np.random.get_state()[1].copy()
    self.assertEqual(plotting.iqm_interval(np.array(FINALS), reps=2000), (iqm, low, high))
    np.testing.assert_array_equal(np.random.get_state()[1], state)
    # Identical seeds: a degenerate interval at the value.
    self.assertEqual(plotting.iqm_interval(np.full(3, 7.0), reps=100), (7.0, 7.0, 7.0))

  def test_aligned_interpolates_to_the_first_run_and_the_shortest_end(self):
    a = plotting.RunCurve(None, "t", "m", 1, 0, np.array([0, 100, 200, 300]),
                          np.array([0.0, 1.0, 2.0, 3.0]))
    b = plotting.RunCurve(None, "t", "m", 1, 1, np.array([0, 50, 150, 250]),
                          np.array([0.0, 10.0, 20.0, 30.0]))
    steps, returns = plotting.aligned([a, b])
    self.assertEqual(steps.tolist(), [0, 100, 200])
    self.assertEqual(returns.tolist(), [[0.0, 1.0, 2.0], [0.0, 15.0, 25.0]])


class TableTest(absltest.TestCase):

  def test_summary_by_method_and_by_alpha(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    curves = [plotting.load_curve(d) for d in plotting.find_runs([root])]
    self.assertLen(curves, 20)
    rows = {(r["task"], r["label"]): r
            for r in plotting.summary(plotting.group(curves, "method"), reps=2000, evaluations=1)}
    self.assertEqual(set(rows), {("walker-walk", "ppo"), ("walker-walk", "rlff"),
                                 ("cheetah-run", "ppo (dense)"), ("cheetah-run", "rlff")})
    ppo = rows["walker-walk", "ppo"]
    self.assertEqual((ppo["seeds"], ppo["final_step"]), (5, 3000))
    self.assertAlmostEqual(ppo["mean"], 400.0)
    self.assertAlmostEqual(ppo["std"], 353.5533906, places=5)
    self.assertAlmostEqual(ppo["se"], 158.1138830, places=5)
    self.assertAlmostEqual(ppo["iqm"], 300.0)
    self.assertEqual(ppo["lowest"], 100.0)
    self.assertAlmostEqual(ppo["last_mean"], ppo["mean"])  # One evaluation: the last one.
    flat = rows["walker-walk", "rlff"]
    self.assertEqual((flat["mean"], flat["std"], flat["iqm"], flat["iqm_low"], flat["iqm_high"]),
                     (50.0, 0.0, 50.0, 50.0, 50.0))
    self.assertAlmostEqual(rows["cheetah-run", "ppo (dense)"]["mean"], 5.0)
    by_alpha = plotting.summary(plotting.group(curves, "alpha"), reps=100)
    self.assertEqual({(r["task"], r["label"]) for r in by_alpha},
                     {("walker-walk", "alpha=10"), ("cheetah-run", "alpha=1"),
                      ("cheetah-run", "alpha=5")})

  def test_summary_by_arm_keeps_variants_of_one_method_apart(self):
    root = pathlib.Path(self.create_tempdir().full_path)
    for arm, mode_dir, final in (("rlff", "rlff-alpha10", 10.0),
                                 ("rlff-shared", "rlff-shared-alpha10", 20.0),
                                 ("rlff (sample)", "rlff-alpha10-sample", 30.0)):
      for seed in range(2):
        run = root / "walker-walk" / mode_dir / f"seed{seed}"
        run.mkdir(parents=True)
        (run / "config.json").write_text(json.dumps(
            {"task": "walker-walk", "method": "rlff", "alpha": 10, "seed": seed,
             "shaping": {"advantage": "shared_critic" if "shared" in arm else "aux_critic"}}))
        (run / "metrics.csv").write_text(f"step,eval/episode_return\n1000,{final}\n")
    curves = [plotting.load_curve(d) for d in plotting.find_runs([root])]
    by_arm = {r["label"]: r["mean"] for r in plotting.summary(
        plotting.group(curves, "arm"), reps=100, evaluations=1)}
    self.assertEqual(by_arm, {"rlff": 10.0, "rlff-shared": 20.0, "rlff (sample)": 30.0})
    self.assertEqual({r["label"] for r in plotting.summary(
        plotting.group(curves, "method"), reps=100, evaluations=1)}, {"rlff"})

  def test_final_return_is_the_mean_of_the_last_evaluations(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    curves = [plotting.load_curve(d) for d in plotting.find_runs([root])]
    grouped = plotting.group(curves, "method")
    last = {r["label"]: r for r in plotting.summary(grouped, reps=100, evaluations=1)
            if r["task"] == "walker-walk"}
    two = {r["label"]: r for r in plotting.summary(grouped, reps=100, evaluations=2)
           if r["task"] == "walker-walk"}
    self.assertAlmostEqual(two["ppo"]["mean"], 0.75 * last["ppo"]["mean"])  # (f/2 + f) / 2.
    self.assertAlmostEqual(two["ppo"]["last_mean"], last["ppo"]["mean"])
    self.assertEqual(two["ppo"]["evaluations"], 2)
    self.assertIn("mean of its last 2 evaluations", plotting.markdown(list(two.values())))
    np.testing.assert_allclose(plotting.final_returns(np.array([[1.0, 2.0, 3.0, 5.0]]), 2), [4.0])

  def test_mixed_configs_are_named(self):
    root = self.create_tempdir().full_path
    a = plotting.load_curve(make_run(root, "t-a", "ppo", 1, 0, [1], [1.0], ppo={"epochs": 10}))
    b = plotting.load_curve(make_run(root, "t-a", "ppo", 1, 1, [1], [1.0], ppo={"epochs": 5}))
    self.assertEqual(plotting.mixed_settings([a, b]), ["ppo.epochs"])
    c = plotting.load_curve(make_run(root, "t-a", "ppo", 1, 2, [1], [1.0], ppo={"epochs": 10},
                                     runtime={"num_actors": 4}))
    self.assertEqual(plotting.mixed_settings([a, c]), [])


def plot(*args):
  return subprocess.run([sys.executable, str(ROOT / "launch" / "plot.py"), *args],
                        capture_output=True, text=True, timeout=300, cwd=ROOT,
                        env={**os.environ, "MPLBACKEND": "Agg"})


class FigureTest(absltest.TestCase):

  def _ylabel(self, **kwargs) -> str:
    """The y label of the figure plotting.figure draws, caught as it closes the figure."""
    root = self.create_tempdir().full_path
    synthetic(root)
    grouped = plotting.group([plotting.load_curve(r) for r in plotting.find_runs([root])], "method")
    import matplotlib.pyplot as plt
    with mock.patch.object(plt, "close") as close:
      plotting.figure(grouped, f"{self.create_tempdir().full_path}/fig", **kwargs)
    (fig,), _ = close.call_args
    label = fig.axes[0].get_ylabel()
    plt.close("all")
    return label

  def test_the_y_axis_names_the_metric_plotted(self):
    self.assertEqual(self._ylabel(), "dense evaluation return")
    self.assertEqual(self._ylabel(metric="eval/episode_forward"), "eval/episode_forward")


class PlotCommandTest(absltest.TestCase):

  def test_figures_and_tables_on_disk(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    out = self.create_tempdir().full_path
    result = plot(f"--runs={root}", f"--out={out}", "--name=fig", "--reps=500",
                  "--labels=ppo (dense),ppo,rlff", "--final_evaluations=1")
    self.assertEqual(result.returncode, 0, result.stderr)
    for suffix in (".png", ".pdf", ".md", ".csv"):
      self.assertGreater(os.path.getsize(f"{out}/fig{suffix}"), 100, suffix)
    with open(f"{out}/fig.png", "rb") as f:
      self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
    table = pathlib.Path(out, "fig.md").read_text()
    self.assertIn("| walker-walk | ppo | 5 | 400.0 ± 353.6 | 158.1 | 300.0 [", table)
    self.assertIn("| walker-walk | rlff | 5 | 50.0 ± 0.0 | 0.0 | 50.0 [50.0, 50.0] |", table)
    self.assertIn("Made by `python launch/plot.py --runs=", table)
    with open(f"{out}/fig.csv", newline="") as f:
      rows = list(csv.DictReader(f))
    self.assertEqual([(r["task"], r["label"]) for r in rows],
                     [("cheetah-run", "ppo (dense)"), ("cheetah-run", "rlff"),
                      ("walker-walk", "ppo"), ("walker-walk", "rlff")])
    self.assertAlmostEqual(float(rows[2]["se"]), 158.114, places=3)
    self.assertIn("400.0 ± 353.6", result.stdout)

  def test_unfinished_runs_are_left_out_unless_asked(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    run = make_run(root, "walker-walk", "ppo", 10, 9, [1000], [900.0])  # Still running:
    config = json.loads((run / "config.json").read_text())             # 1000 of 3000 steps.
    (run / "config.json").write_text(json.dumps({**config, "steps": 3000}))
    out = self.create_tempdir().full_path
    result = plot(f"--runs={root}", f"--out={out}", "--reps=200", "--final_evaluations=1",
                  "--tasks=walker-walk", "--labels=ppo")
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertIn("left out 1 unfinished run(s)", result.stderr)
    self.assertIn("| walker-walk | ppo | 5 | 400.0 ± 353.6 |", result.stdout)
    kept = plot(f"--runs={root}", f"--out={out}", "--reps=200", "--final_evaluations=1",
                "--tasks=walker-walk", "--labels=ppo", "--include_unfinished")
    self.assertIn("| walker-walk | ppo | 6 |", kept.stdout)

  def test_alpha_figure_of_one_method(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    out = self.create_tempdir().full_path
    result = plot(f"--runs={root}", f"--out={out}", "--name=alphas", "--reps=200",
                  "--group_by=alpha", "--methods=rlff", "--seeds=0,1,2", "--final_evaluations=1")
    self.assertEqual(result.returncode, 0, result.stderr)
    with open(f"{out}/alphas.csv", newline="") as f:
      rows = [(r["task"], r["label"], r["mean"]) for r in csv.DictReader(f)]
    self.assertEqual(rows, [("cheetah-run", "alpha=5", "30"), ("walker-walk", "alpha=10", "50")])
    self.assertIn("| walker-walk | alpha=10 | 3 |", pathlib.Path(out, "alphas.md").read_text())

  def test_alphas_filter_keeps_an_arm_to_one_sparsity(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    for seed in range(3):  # The same arm at another alpha, far from alpha 10's flat 50.
      make_run(root, "walker-walk", "rlff", 20, seed, [1000, 2000, 3000], [500.0] * 3)
    out = self.create_tempdir().full_path
    args = (f"--runs={root}", f"--out={out}", "--reps=200", "--final_evaluations=1",
            "--tasks=walker-walk", "--labels=rlff", "--group_by=arm")
    both = plot(*args)
    self.assertIn("| walker-walk | rlff | 8 |", both.stdout)
    self.assertIn("mixes runs whose configs differ in alpha", both.stderr)
    one = plot(*args, "--alphas=1,10")
    self.assertEqual(one.returncode, 0, one.stderr)
    self.assertIn("| walker-walk | rlff | 5 | 50.0 ± 0.0 |", one.stdout)

  def test_arms_filter_leaves_out_an_arms_variants(self):
    root = self.create_tempdir().full_path
    synthetic(root)
    for seed in (10, 11, 12):  # A variant of rlff at rlff's alpha: method rlff, another arm.
      run = make_run(root, "walker-walk", "rlff", 10, seed, [1000, 2000, 3000], [500.0] * 3)
      arm = pathlib.Path(root, "walker-walk", "rlff-shared-alpha10")
      arm.mkdir(exist_ok=True)
      run.rename(arm / run.name)
    out = self.create_tempdir().full_path
    args = (f"--runs={root}", f"--out={out}", "--reps=200", "--final_evaluations=1",
            "--tasks=walker-walk", "--group_by=alpha", "--methods=rlff")
    self.assertIn("| walker-walk | alpha=10 | 8 |", plot(*args).stdout)
    self.assertIn("| walker-walk | alpha=10 | 5 | 50.0 ± 0.0 |", plot(*args, "--arms=rlff").stdout)
    self.assertIn("| walker-walk | alpha=10 | 3 | 500.0 ± 0.0 |",
                  plot(*args, "--arms=rlff-shared").stdout)

  def test_no_runs_is_one_line(self):
    empty = self.create_tempdir().full_path
    result = plot(f"--runs={empty}")
    self.assertEqual(result.returncode, 2)
    self.assertEqual(result.stderr.strip(), f"plot.py: error: no evaluated runs under {empty}")


if __name__ == "__main__":
  absltest.main()
