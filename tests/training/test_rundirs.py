"""Run directories: one layout for runs and sweeps, and reading a run back."""

import os
import pathlib
import signal
import subprocess
import sys

from absl.testing import absltest

from rlff.errors import UserError
from rlff.training import rundirs
from rlff.training.train import train
from tests.helpers import ROOT, tiny_config


class RunDirsTest(absltest.TestCase):

  def test_layout(self):
    config = tiny_config(alpha=15, seed=3)
    self.assertEqual(str(rundirs.default_run_dir(config)),
                     "runs/cartpole-balance/ppo-alpha15/seed3")
    self.assertEqual(str(rundirs.default_run_dir(tiny_config(sparse_mode="sample"))),
                     "runs/cartpole-balance/ppo-alpha1-sample/seed0")
    self.assertEqual(str(rundirs.run_dir("/r", "walker-walk", "ppo-dense", 1, 2)),
                     "/r/walker-walk/ppo-dense-alpha1/seed2")

  def test_a_variant_and_its_method_never_share_a_directory(self):
    from configs import cheetah
    relative = cheetah.get_config("method=rlff-relative,alpha=1000,seed=60")
    self.assertEqual(str(rundirs.default_run_dir(relative)),
                     "runs/cheetah-run/rlff-relative-alpha1000/seed60")
    self.assertEqual(str(rundirs.default_run_dir(cheetah.get_config("alpha=1000,seed=60"))),
                     "runs/cheetah-run/rlff-alpha1000/seed60")

  def test_arm_of_a_run_directory(self):
    self.assertEqual(rundirs.arm_of(rundirs.run_dir("/r", "walker-walk", "rlff-shared", 10, 3)),
                     "rlff-shared")
    self.assertEqual(rundirs.arm_of(rundirs.run_dir("/r", "walker-walk", "rlff", 10, 3, "sample")),
                     "rlff (sample)")
    self.assertIsNone(rundirs.arm_of("/r/walker-walk/somewhere/seed0"))

  def test_load_agent_of_a_run(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False)
    agent, config, info = rundirs.load_agent(run_dir, "latest")
    self.assertEqual(config.task, "cartpole-balance")
    self.assertEqual(info["step"], 768)
    best = rundirs.checkpoint_path(run_dir, "best")
    self.assertEqual(best.name, rundirs.BEST)
    self.assertGreater(agent.normalizer.count.item(), 0)  # The normalizer came with it.

  def test_final_return_is_the_mean_of_the_last_evaluations(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    self.assertIsNone(rundirs.final_return(run_dir, 5))
    (run_dir / "metrics.csv").write_text(
        "step,eval/episode_return\n1,\n2,10\n3,\n4,20\n5,30\n6,\n")
    self.assertEqual(rundirs.evaluations(run_dir), [(2, 10.0), (4, 20.0), (5, 30.0)])
    self.assertEqual(rundirs.final_return(run_dir, 2), 25.0)
    self.assertEqual(rundirs.final_return(run_dir, 5), 20.0)

  def test_a_second_process_is_refused_until_the_holder_dies(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from rlff.training import rundirs; "
         f"lock = rundirs.Lock({str(run_dir)!r}).acquire(); print('held', flush=True); "
         "time.sleep(60)"],
        stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
      self.assertEqual(holder.stdout.readline().strip(), "held")
      with self.assertRaisesRegex(UserError, f"is in use by another run \\(pid {holder.pid}\\)"):
        train(tiny_config(), run_dir, tensorboard=False)
      self.assertEqual([p.name for p in run_dir.iterdir()], [".lock"])
    finally:
      os.kill(holder.pid, signal.SIGKILL)  # The kernel drops a dead process's lock.
      holder.wait()
    self.assertEqual(train(tiny_config(), run_dir, tensorboard=False)["step"], 768)

  def test_errors(self):
    empty = self.create_tempdir().full_path
    with self.assertRaisesRegex(UserError, "is not a run directory"):
      rundirs.load_config(empty)
    (pathlib.Path(empty) / "config.json").write_text("{")
    with self.assertRaisesRegex(UserError, "not valid JSON"):
      rundirs.load_config(empty)
    with self.assertRaisesRegex(UserError, "has no checkpoint"):
      rundirs.checkpoint_path(empty, "latest")
    with self.assertRaisesRegex(UserError, "no checkpoint file /no/such.pt"):
      rundirs.checkpoint_path(empty, "/no/such.pt")


if __name__ == "__main__":
  absltest.main()
