"""The local sweep backend through launch/sweep.py: skipping finished runs, resuming a killed
one, reporting failures, stopping on SIGTERM."""

import os
import pathlib
import signal
import subprocess
import sys
import time

from absl.testing import absltest

from rlff.training import rundirs
from rlff.sweeps import sweep
from tests.helpers import EAGER, read_metrics

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCRIPTS = sweep.Scripts.in_checkout(ROOT)
SWEEP = [sys.executable, str(ROOT / "launch" / "sweep.py")]
TINY = ["--tasks=cartpole-balance", "--alphas=1", "--parallel=1", "--actors_per_run=1",
        "--set=runtime.kind=inprocess", "--set=ppo.num_envs=4", "--set=ppo.unroll_length=64",
        "--set=ppo.epochs=1", "--set=eval.episodes=1", "--set=eval.every_steps=0",
        "--set=checkpoint.every_steps=256", "--set=network.policy_hidden=(8,)", EAGER]


def run_sweep(*args, timeout=300):
  return subprocess.run([*SWEEP, *TINY, *args], capture_output=True, text=True, timeout=timeout,
                        cwd=ROOT)


def pids_running(run_dir: str) -> list[int]:
  """The processes whose command line names `run_dir` (the run's launch/run.py)."""
  pids = []
  for entry in pathlib.Path("/proc").iterdir():
    if entry.name.isdigit():
      try:
        if f"--run_dir={run_dir}".encode() in (entry / "cmdline").read_bytes():
          pids.append(int(entry.name))
      except OSError:
        pass
  return pids


class SweepTest(absltest.TestCase):

  def test_skips_finished_and_resumes_a_killed_run(self):
    root = self.create_tempdir().full_path
    steps = "--steps=6400"
    first = run_sweep(f"--root={root}", "--methods=ppo", "--seeds=0", steps)
    self.assertEqual(first.returncode, 0, first.stdout + first.stderr)
    self.assertRegex(first.stdout, r"done +cartpole-balance/ppo-alpha1/seed0  eval return")

    # The second sweep skips seed 0 and starts seed 1, which is killed (SIGKILL) mid-run.
    killed_dir = f"{root}/cartpole-balance/ppo-alpha1/seed1"
    proc = subprocess.Popen([*SWEEP, *TINY, f"--root={root}", "--methods=ppo", "--seeds=0,1",
                             steps], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=ROOT)
    deadline = time.time() + 120
    while time.time() < deadline and (sweep.checkpoint_step(killed_dir) or 0) < 1024:
      time.sleep(0.05)
    for pid in pids_running(killed_dir):
      os.kill(pid, signal.SIGKILL)
    out, _ = proc.communicate(timeout=120)
    self.assertEqual(proc.returncode, 1, out)
    self.assertRegex(out, r"skipped +cartpole-balance/ppo-alpha1/seed0  finished at step 6400")
    self.assertRegex(out, r"failed +cartpole-balance/ppo-alpha1/seed1")
    killed_at = sweep.checkpoint_step(killed_dir)
    self.assertBetween(killed_at, 1024, 6400 - 256)

    third = run_sweep(f"--root={root}", "--methods=ppo", "--seeds=0,1", steps)
    self.assertEqual(third.returncode, 0, third.stdout + third.stderr)
    self.assertRegex(third.stdout, r"skipped +cartpole-balance/ppo-alpha1/seed0")
    self.assertRegex(third.stdout, r"resumed +cartpole-balance/ppo-alpha1/seed1  eval return")
    self.assertIn("1 resumed, 1 skipped", third.stdout)
    log = pathlib.Path(root, "logs", "cartpole-balance_ppo-alpha1_seed1.log").read_text()
    self.assertIn(f"resuming {killed_dir} from step {killed_at}", log)
    steps_logged = [int(r["step"]) for r in read_metrics(killed_dir)]
    self.assertEqual(steps_logged, list(range(256, 6400 + 1, 256)))

  def test_an_archived_sweep_carries_on_under_another_root(self):
    root, elsewhere = self.create_tempdir().full_path, self.create_tempdir().full_path
    grid = ["--methods=ppo", "--seeds=0,1", "--steps=512"]
    self.assertEqual(run_sweep(f"--root={root}", "--methods=ppo", "--seeds=0",
                               "--steps=512").returncode, 0)
    archived = run_sweep(f"--root={root}", *grid, f"--archive={root}/record.tar.xz")
    self.assertEqual(archived.returncode, 0, archived.stderr)
    self.assertIn("record.tar.xz: 1 finished runs of 2", archived.stdout)
    subprocess.run(["tar", "-xJf", f"{root}/record.tar.xz", "-C", elsewhere], check=True)
    carried_on = run_sweep(f"--root={elsewhere}", *grid)
    self.assertEqual(carried_on.returncode, 0, carried_on.stdout + carried_on.stderr)
    self.assertRegex(carried_on.stdout,
                     r"skipped +cartpole-balance/ppo-alpha1/seed0  finished at step 512")
    self.assertRegex(carried_on.stdout, r"done +cartpole-balance/ppo-alpha1/seed1")
    refused = run_sweep(f"--root={root}", *grid, f"--archive={root}/record.zip")
    self.assertEqual((refused.returncode, refused.stderr.strip().count("\n")), (2, 0),
                     refused.stderr)
    self.assertIn("the archive is a .tar.xz", refused.stderr)

  def test_a_failing_run_is_reported_and_the_others_finish(self):
    root = self.create_tempdir().full_path
    # ppo needs no demonstrations; pofd does, and the file does not exist.
    result = run_sweep(f"--root={root}", "--methods=pofd,ppo", "--seeds=0", "--steps=512",
                       "--set=demos.path=/no/such.npz")
    self.assertEqual(result.returncode, 1)
    self.assertRegex(result.stdout,
                     r"failed +cartpole-balance/pofd-alpha1/seed0  /no/such.npz: no such file")
    self.assertRegex(result.stdout, r"done +cartpole-balance/ppo-alpha1/seed0")
    self.assertIn("1 done, 1 failed", result.stdout)

  def test_sigterm_stops_runs_with_a_checkpoint(self):
    root = self.create_tempdir().full_path
    run_dir = f"{root}/cartpole-balance/ppo-alpha1/seed0"
    proc = subprocess.Popen([*SWEEP, *TINY, f"--root={root}", "--methods=ppo", "--seeds=0,1",
                             "--steps=200000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT)
    deadline = time.time() + 120
    while time.time() < deadline and (sweep.checkpoint_step(run_dir) or 0) < 512:
      time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    self.assertEqual(proc.returncode, 1)
    self.assertRegex(out, r"stopped +cartpole-balance/ppo-alpha1/seed0  at step \d+; run the "
                          "sweep again to resume")
    self.assertRegex(out, r"stopped +cartpole-balance/ppo-alpha1/seed1  not started")
    self.assertFalse(pathlib.Path(root, "cartpole-balance/ppo-alpha1/seed1").exists())
    self.assertGreater(sweep.checkpoint_step(run_dir), 512)
    self.assertEqual(int(read_metrics(run_dir)[-1]["step"]), sweep.checkpoint_step(run_dir))


  def test_a_run_that_is_already_running_is_not_started_twice(self):
    root = self.create_tempdir().full_path
    run_dir = pathlib.Path(root, "cartpole-balance/ppo-alpha1/seed0")
    run_dir.mkdir(parents=True)
    lock = rundirs.Lock(run_dir).acquire()  # This process stands for the running run.
    try:
      result = run_sweep(f"--root={root}", "--methods=ppo", "--seeds=0", "--steps=512")
    finally:
      lock.release()
    self.assertEqual(result.returncode, 1)
    self.assertRegex(result.stdout, r"failed +cartpole-balance/ppo-alpha1/seed0  .* is in use by "
                     rf"another run \(pid {os.getpid()}\)")
    self.assertEqual([p.name for p in run_dir.iterdir()], [".lock"])

if __name__ == "__main__":
  absltest.main()
