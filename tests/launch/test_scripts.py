"""launch/run.py and launch/bench.py as a user runs them, in subprocesses."""

import pathlib
import signal
import subprocess
import sys
import time

from absl.testing import absltest, parameterized

from tests.helpers import EAGER, read_metrics

ROOT = pathlib.Path(__file__).resolve().parents[2]
RUN = [sys.executable, str(ROOT / "launch" / "run.py")]
WALKER = str(ROOT / "configs" / "walker.py")
# Eager (no compilation in each process: the compiled step has its own tests).
TINY = ["--config.method=ppo", "--config.ppo.num_envs=4", "--config.ppo.unroll_length=64",
        "--config.ppo.epochs=2", "--config.eval.episodes=1", "--config.eval.every_steps=1024",
        "--config.runtime.compiled_update=false", "--notensorboard"]


def run(*args, timeout=300, **kwargs):
  return subprocess.run([*RUN, *args], capture_output=True, text=True, timeout=timeout,
                        cwd=kwargs.pop("cwd", ROOT), **kwargs)


class RunTest(parameterized.TestCase):

  def test_a_name_the_file_system_refuses_is_one_line_before_any_work(self):
    root = pathlib.Path(self.create_tempdir().full_path)
    for bad, message in ((root / ("x" * 300) / "seed0", "--run_dir: the name x"),
                         (root / "a\x01b" / ("y" * 256), "longer than the")):
      result = run(f"--config={WALKER}:task=cartpole-balance,steps=512", f"--run_dir={bad}",
                   *TINY)
      self.assertEqual(result.returncode, 2, result.stderr)
      self.assertNotIn("Traceback", result.stderr)
      lines = [line for line in result.stderr.splitlines() if line.strip()]
      self.assertLen(lines, 1, result.stderr)
      self.assertIn(message, lines[0])
    self.assertEqual(list(root.iterdir()), [])  # Nothing was made.
    sweep = subprocess.run([sys.executable, str(ROOT / "launch" / "sweep.py"),
                            f"--root={root / ('z' * 300)}", "--dry_run"], capture_output=True,
                           text=True, timeout=120, cwd=ROOT)
    self.assertEqual(sweep.returncode, 2, sweep.stderr)
    self.assertRegex(sweep.stderr.strip(), r"^sweep.py: error: --root: the name z+\.\.\. is 300 "
                     "bytes")

  def test_a_compiler_cache_under_a_file_costs_the_run_nothing(self):
    """TORCHINDUCTOR_CACHE_DIR under a file (an odd HOME on a cluster): torch cannot make its
    cache, which even the eager update's Adam needs; the run warns in one line and trains. With
    it, a TMPDIR too long for a socket: the actors start without their forkserver."""
    import json
    import os
    from rlff.training import layout
    root = pathlib.Path(self.create_tempdir().full_path)
    (root / "a-file").write_text("")
    run_dir = root / "run"
    auto = [flag for flag in TINY if "compiled_update" not in flag]
    temporary = root / ("t" * 100)  # Too long a path for the forkserver's AF_UNIX socket.
    temporary.mkdir()
    result = run(f"--config={WALKER}:task=cartpole-balance,steps=512", f"--run_dir={run_dir}",
                 *auto, env={**os.environ, "TORCHINDUCTOR_CACHE_DIR": str(root / "a-file/c"),
                             "TMPDIR": str(temporary)})
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertEqual(list(temporary.iterdir()), [])  # The private cache went with the run.
    self.assertIn("the actors' forkserver could not start", result.stderr)
    self.assertNotIn("Traceback", result.stderr)
    self.assertLen(read_metrics(run_dir), 2)
    self.assertFalse(json.loads((run_dir / "config.json").read_text())["runtime"][
        "compiled_update"])
    if layout.has_compiler():  # Otherwise the layout chose the eager update to begin with.
      warned = [line for line in result.stderr.splitlines() if "cannot be made" in line]
      self.assertLen(warned, 1)

  def test_short_run_with_worker_processes(self):
    run_dir = self.create_tempdir().full_path
    result = run(f"--config={WALKER}:task=cartpole-balance,steps=1024", f"--run_dir={run_dir}",
                 *TINY)
    self.assertEqual(result.returncode, 0, result.stderr)
    rows = read_metrics(run_dir)
    self.assertLen(rows, 4)
    self.assertTrue(rows[-1]["eval/episode_return"])
    self.assertIn("steps/s", result.stderr)
    self.assertIn("ETA", result.stderr)
    self.assertTrue((pathlib.Path(run_dir) / "checkpoints" / "latest").exists())

  def test_sigterm_saves_and_resume_finishes(self):
    run_dir = self.create_tempdir().full_path
    args = [f"--config={WALKER}:task=cartpole-balance,steps=200000", f"--run_dir={run_dir}",
            *TINY]
    proc = subprocess.Popen([*RUN, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT)
    metrics = pathlib.Path(run_dir) / "metrics.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not metrics.exists()
                                      or len(metrics.read_text().splitlines()) < 3):
      time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    self.assertEqual(proc.returncode, 0, stderr)
    self.assertIn("SIGTERM received", stderr)
    self.assertIn("--resume", stderr)
    stopped_at = int(read_metrics(run_dir)[-1]["step"])
    self.assertLess(stopped_at, 200000)
    # Continue to a nearby total: the resumed run starts where the checkpoint left off.
    result = run(f"--config={WALKER}:task=cartpole-balance,steps=200000", f"--run_dir={run_dir}",
                 *TINY, "--resume", "--config.steps=" + str(stopped_at + 512))
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertIn(f"resuming {run_dir} from step {stopped_at}", result.stderr)
    steps = [int(r["step"]) for r in read_metrics(run_dir)]
    self.assertEqual(steps, sorted(set(steps)))
    self.assertEqual(steps[-1], stopped_at + 512)

  @parameterized.parameters(
      ([f"--config={WALKER}:alpha=0"], "alpha must be an integer >= 1, got 0"),
      ([f"--config={WALKER}:method=sac"], "unknown method 'sac'"),
      ([f"--config={WALKER}:method=pofd", "--config.demos.path=/no/such.npz"],
       "/no/such.npz: no such file"),
      ([f"--config={WALKER}:foo=3"], "unknown config key 'foo'"),
      ([f"--config={WALKER}:task=fly"], "unknown task 'walker-fly'"),
      (["--config.steps=-1"], "steps must be a positive integer, got -1"),
      (["--config.ppo.lr=1"], "no config field 'lr'"),
      (["--config.ppo.nosuch=1"], "no config field 'nosuch' (in --config.ppo.nosuch=1)"),
      (["--config.ppo.num_minibatches=3"], "ppo.num_minibatches=3 does not divide the batch"),
      (["--resume", "--run_dir=runs/rlff-no-such-run-dir"], "--resume: runs/rlff-no-such-run-dir "
       "holds no run, no checkpoint to continue from"),
      (["--run_dir=/etc/hostname"], "--run_dir /etc/hostname is a file, not a directory"),
      (["--run_dir=/etc/hostname/run"], "/etc/hostname is a file, not a directory"),
      (["--config.alpha=abc"], "--config.alpha=abc"),
      (["--config=/no/such/config.py"], "No such file or directory"),
      (["--no_such_flag"], "Unknown command line flag 'no_such_flag'"),
  )
  def test_bad_input_is_one_line_and_nonzero(self, args, message):
    result = run(*args, timeout=120)
    self.assertNotEqual(result.returncode, 0)
    self.assertNotIn("Traceback", result.stderr)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    self.assertLen(lines, 1, result.stderr)
    self.assertIn(message, lines[0])
    self.assertTrue(lines[0].startswith("run.py: error: "), lines[0])

  def test_existing_run_is_not_overwritten(self):
    run_dir = self.create_tempdir().full_path
    args = [f"--config={WALKER}:task=cartpole-balance,steps=256", f"--run_dir={run_dir}", *TINY]
    self.assertEqual(run(*args).returncode, 0)
    before = (pathlib.Path(run_dir) / "metrics.csv").read_bytes()
    result = run(*args)
    self.assertEqual(result.returncode, 2)
    self.assertIn("already holds a run; pass --resume", result.stderr)
    self.assertEqual((pathlib.Path(run_dir) / "metrics.csv").read_bytes(), before)


  def test_diverging_learning_stops_with_one_line_and_the_last_good_checkpoint(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    result = run(f"--config={ROOT / 'configs' / 'cheetah.py'}:steps=16384,alpha=5,method=ppo",
                 "--config.ppo.learning_rate=1e6", "--config.ppo.num_envs=8",
                 "--config.checkpoint.every_steps=1024", "--config.runtime.compiled_update=false",
                 "--notensorboard", f"--run_dir={run_dir}", timeout=300)  # Eager: half the time.
    self.assertEqual(result.returncode, 2, result.stderr)
    self.assertNotIn("Traceback", result.stderr)
    error = [line for line in result.stderr.splitlines() if "run.py: error:" in line]
    self.assertLen(error, 1, result.stderr)
    self.assertRegex(error[0], r"iteration \d+: (non-finite .* after the update|the physics "
                     r"diverged).*; stopped, (the last good checkpoint \(ckpt-\d+.pt\) is kept|no "
                     r"checkpoint was written yet)")
    text = (run_dir / "metrics.csv").read_text()
    self.assertNotIn("nan", text.lower())
    self.assertNotIn("inf", text.lower())


class BenchTest(parameterized.TestCase):

  def bench(self, *args) -> list[dict]:
    """bench.py's JSON lines, after checking that it succeeded."""
    result = subprocess.run([sys.executable, str(ROOT / "launch" / "bench.py"), *args],
                            capture_output=True, text=True, timeout=300, cwd=ROOT)
    self.assertEqual(result.returncode, 0, result.stderr)
    import json
    return [json.loads(line) for line in result.stdout.splitlines()]

  def test_each_methods_cost_beside_ppos_in_one_run(self):
    records = self.bench("--task=Hopper-v5", "--methods=sil,rlff-relative", "--train_steps=1024",
                         "--repeats=2", EAGER, "--set=alpha=1000", "--set=ppo.num_envs=4",
                         "--set=ppo.unroll_length=64", "--set=eval.episodes=1")
    self.assertEqual([(r["name"], r["method"]) for r in records],
                     [("method_cost", "ppo"), ("method_cost", "sil"),
                      ("method_cost", "rlff-relative")])
    self.assertEqual(records[0]["ratio_to_ppo"], 1.0)
    self.assertTrue(all(r["sps"] > 0 and r["alpha"] == 1000 and r["rounds"] == 2
                        and r["ratio_min"] <= r["ratio_to_ppo"] <= r["ratio_max"]
                        for r in records))
    self.assertGreater(records[1]["method_loss_seconds"], 0.0)  # SIL's own loss.
    self.assertGreater(records[2]["disc_seconds"], 0.0)         # D's update.

  def test_prints_json_lines(self):
    records = self.bench("--task=cartpole-balance", "--seconds=0.2", "--train_steps=768",
                         "--repeats=1", "--train_against=ppo.epochs=2", "--overlap", EAGER,
                         "--set=ppo.num_envs=4", "--set=ppo.unroll_length=64",
                         "--set=eval.episodes=1")  # Three iterations of 256 steps each.
    self.assertEqual([r["name"] for r in records],
                     ["raw_mj_step", "env_step", "env_step_allcores", "rlff_env_step", "batch",
                      "batch_allcores", "actor_1proc", "actor_allcores", "train",
                      "train_policy_lag", "train_against"])
    self.assertEqual(records[-2]["settings"], {"runtime.policy_lag": 1})
    self.assertEqual(records[-1]["settings"], {"ppo.epochs": 2})
    self.assertGreater(records[-1]["learner_ratio"], 0)
    records = records[:-2]
    self.assertTrue(all(r["sps"] > 0 for r in records))
    self.assertEqual(records[0]["ratio_to_raw_mj_step"], 1.0)
    self.assertIn("ratio_to_raw_mj_step", records[4])
    for record in (records[0], records[-1]):  # Linux: a share of CPU time, else None.
      self.assertTrue(record["cpu_steal"] is None or 0 <= record["cpu_steal"] <= 1, record)

  @parameterized.parameters("--train_against", "--set")
  def test_a_setting_that_is_no_config_field_is_one_line_before_any_measurement(self, flag):
    result = subprocess.run([sys.executable, str(ROOT / "launch" / "bench.py"),
                             "--task=cartpole-balance", f"{flag}=ppo.epoch=2"],
                            capture_output=True, text=True, timeout=120, cwd=ROOT)
    self.assertNotEqual(result.returncode, 0)
    self.assertNotIn("Traceback", result.stderr)
    self.assertEqual(result.stdout, "")
    self.assertIn(f"{flag}=ppo.epoch", result.stderr.strip().splitlines()[-1])

  def test_update_only_reports_the_step_by_minibatch_size_and_its_fit(self):
    # --set reaches the measured config: 2 minibatches of 2048 instead of the default 4 of 1024.
    records = self.bench("--update_only", "--task=cartpole-balance", "--repeats=1", EAGER,
                         "--set=ppo.num_minibatches=2")
    steps, cost = records[:-1], records[-1]
    self.assertEqual({r["name"] for r in steps}, {"update_step"})
    self.assertEqual([r["minibatch"] for r in steps], [128, 256, 512, 1024, 2048, 4096])
    self.assertTrue(all(r["ms_per_step"] > 0 for r in steps))
    self.assertEqual(cost["name"], "update_cost")
    self.assertEqual(cost["minibatch"], 2048)
    self.assertEqual(cost["fitted_sizes"], [128, 256, 512, 1024, 2048])
    self.assertEqual(cost["ms_per_step"], steps[4]["ms_per_step"])
    self.assertAlmostEqual(cost["half_minibatch_ratio"],
                           steps[3]["ms_per_step"] / steps[4]["ms_per_step"], places=2)
    self.assertAlmostEqual(cost["update_seconds"], cost["ms_per_step"] * 20 / 1000, places=3)
    self.assertGreater(cost["ms_per_1000_samples"], 0)

  def test_update_only_against_other_settings_times_both_updates(self):
    records = self.bench("--update_only", "--task=cartpole-balance", "--repeats=1", EAGER,
                         "--train_against=ppo.epochs=5",
                         "--train_against=ppo.num_minibatches=2")
    against = records[-1]
    self.assertEqual(against["name"], "update_against")
    self.assertEqual(against["settings"], {"ppo.epochs": 5, "ppo.num_minibatches": 2})
    self.assertGreater(against["against_update_seconds"], 0)
    ratio = against["update_seconds"] / against["against_update_seconds"]
    self.assertAlmostEqual(against["update_ratio"], ratio, delta=0.01 * ratio)  # Rounding.

  def test_env_only_reports_each_task_and_the_peer_figure(self):
    records = self.bench("--env_only", "--peers", "--task=cartpole-balance,walker-walk",
                         "--seconds=0.2", "--repeats=1")
    self.assertEqual([(r["task"], r["name"]) for r in records][5:8],
                     [("cartpole-balance", "batch_allcores"), ("cartpole-balance", "peer_envpool"),
                      ("walker-walk", "raw_mj_step")])
    peer = records[6]
    if "skipped" in peer:
      self.assertEqual(peer["skipped"], "envpool is not installed")
    else:
      self.assertGreater(peer["sps"], 0)
      self.assertGreater(peer["ratio_to_batch"], 0)


if __name__ == "__main__":
  absltest.main()
