"""launch/collect_demos.py: a demonstration file from a tiny run's checkpoint."""

import pathlib
import subprocess
import sys

import numpy as np
from absl.testing import absltest

from rlff.data import demos
from rlff.envs import make_environment
from rlff.training.train import train
from tests.helpers import tiny_config

ROOT = pathlib.Path(__file__).resolve().parents[2]
TASK = "cartpole-balance"


class CollectDemosTest(absltest.TestCase):

  def test_collect_from_a_tiny_run(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False)
    out = pathlib.Path(self.create_tempdir().full_path) / "expert.npz"
    command = [sys.executable, str(ROOT / "launch" / "collect_demos.py"), f"--run_dir={run_dir}",
               "--episodes=2", f"--out={out}"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertIn("2 episodes", result.stdout)
    data = demos.load(out, make_environment(TASK, 0), TASK)
    self.assertEqual(data.num_episodes, 2)
    source = data.metadata["source"]
    self.assertEqual(source["kind"], "expert")
    self.assertEqual(source["run_dir"], run_dir)
    self.assertTrue(source["checkpoint"].endswith("best.pt"))
    self.assertIsNotNone(source["step"])
    # Deterministic: the policy mean, so a second collection is identical.
    again = pathlib.Path(out.parent) / "again.npz"
    subprocess.run(command[:-1] + [f"--out={again}"], check=True, capture_output=True, timeout=300)
    np.testing.assert_array_equal(demos.load(again).actions, data.actions)
    # An existing output is never replaced without --force.
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    self.assertEqual(result.returncode, 2)
    self.assertEqual(result.stderr.strip(),
                     f"collect_demos.py: error: {out} exists; pass --force to replace it")


if __name__ == "__main__":
  absltest.main()
