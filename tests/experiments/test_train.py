"""The train loop: run directory contents, exact resume, what a resume may change."""

import json
import pathlib

import numpy as np
import torch
from absl.testing import absltest

from rlff.experiments import checkpoint
from rlff.errors import UserError
from rlff.experiments.train import train
from rlff.experiments.metrics import columns
from tests.helpers import read_metrics, tiny_config


def final_agent_state(run_dir):
  state = checkpoint.load(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints"))
  return state["learner"]["agent"]


class TrainTest(absltest.TestCase):

  def test_run_directory(self):
    run_dir = self.create_tempdir().full_path
    result = train(tiny_config(), run_dir)
    self.assertEqual(result["step"], 768)
    self.assertFalse(result["stopped"])
    rows = read_metrics(run_dir, drop=())
    self.assertLen(rows, 6)
    self.assertEqual(tuple(rows[0]), columns())
    self.assertEqual([int(r["step"]) for r in rows], [128 * i for i in range(1, 7)])
    self.assertEqual(json.loads((pathlib.Path(run_dir) / "config.json").read_text())["task"],
                     "cartpole-balance")
    self.assertTrue(list(pathlib.Path(run_dir).glob("events.out.tfevents.*")))
    self.assertTrue(rows[-1]["eval/episode_return"])
    self.assertEqual(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints").name,
                     "ckpt-0000000768.pt")

  def test_resume_is_exact(self):
    config = tiny_config(alpha=5)
    straight = self.create_tempdir().full_path
    train(config, straight, tensorboard=False)

    interrupted = self.create_tempdir().full_path
    result = train(config, interrupted, tensorboard=False,
                   callback=lambda row: row["iteration"] == 3)
    self.assertTrue(result["stopped"])
    self.assertEqual(result["step"], 384)
    with self.assertRaisesRegex(UserError, "already holds a run; pass --resume"):
      train(config, interrupted, tensorboard=False)
    result = train(config, interrupted, resume=True, tensorboard=False)
    self.assertEqual(result["step"], 768)

    self.assertEqual(read_metrics(straight), read_metrics(interrupted))
    a, b = final_agent_state(straight), final_agent_state(interrupted)
    for key in a:
      torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)

  def test_resume_rejects_a_different_config(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: True)
    with self.assertRaisesRegex(UserError, r"different config \(alpha: 1 -> 3\)"):
      train(tiny_config(alpha=3), run_dir, resume=True, tensorboard=False)

  def test_resume_with_another_number_of_actors_is_exact(self):
    straight = self.create_tempdir().full_path
    train(tiny_config(), straight, tensorboard=False)
    run_dir = self.create_tempdir().full_path
    train(tiny_config(**{"runtime.num_actors": 2}), run_dir, tensorboard=False,
          callback=lambda row: row["iteration"] == 3)
    for actors in (4, 1):  # More actors, then fewer: each environment keeps its state.
      train(tiny_config(**{"runtime.num_actors": actors}), run_dir, resume=True,
            tensorboard=False, callback=lambda row: row["iteration"] == 4)
    got, want = read_metrics(run_dir), read_metrics(straight)
    self.assertEqual(got[:3], want[:3])  # Before the change: bit for bit.
    # After it, the same run to float rounding: the batched policy's arithmetic depends on how
    # many environments one actor evaluates at once.
    self.assertEqual([r["step"] for r in got], [r["step"] for r in want])
    for a, b in zip(got[3:], want[3:]):
      for key in ("loss/policy", "loss/value", "loss/entropy", "reward/env"):
        np.testing.assert_allclose(float(a[key]), float(b[key]), rtol=1e-2, atol=1e-4, err_msg=key)

  def test_a_run_that_died_before_its_first_checkpoint_starts_over(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    (run_dir / "metrics.csv").write_text("step,iteration\n128,1\n256,2\n")  # No checkpoint.
    train(tiny_config(), run_dir, tensorboard=False)
    self.assertEqual([int(r["step"]) for r in read_metrics(run_dir)], [128 * i for i in range(1, 7)])

  def test_finished_run_is_not_retrained(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False)
    before = (pathlib.Path(run_dir) / "metrics.csv").read_text()
    self.assertEqual(train(tiny_config(), run_dir, resume=True)["step"], 768)
    self.assertEqual((pathlib.Path(run_dir) / "metrics.csv").read_text(), before)


if __name__ == "__main__":
  absltest.main()
