"""The train loop: run directory contents, exact resume, what a resume may change."""

import errno
import json
import os
import pathlib
from unittest import mock

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent import ppo
from rlff.training import checkpoint, rundirs
from rlff.errors import UserError
from rlff.training.train import train
from rlff.training.metrics import columns
from tests.helpers import assert_resume_is_exact, final_agent_state, read_metrics, tiny_config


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

    def stopped(run_dir):
      self.assertEqual(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints").name,
                       "ckpt-0000000384.pt")
      with self.assertRaisesRegex(UserError, "already holds a run; pass --resume"):
        train(config, run_dir, tensorboard=False)

    assert_resume_is_exact(self, config, stopped)

  def test_resume_rejects_a_different_config(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: True)
    with self.assertRaisesRegex(UserError, r"different config \(alpha: 1 -> 3\)"):
      train(tiny_config(alpha=3), run_dir, resume=True, tensorboard=False)

  def test_resume_of_a_run_made_before_the_early_evaluation_interval(self):
    """A run whose config.json predates eval.early_every_steps resumes, evaluating as it did."""
    config = tiny_config(**{"eval.early_every_steps": 0})
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    train(config, run_dir, tensorboard=False, callback=lambda row: row["iteration"] == 3)
    stored = json.loads((run_dir / "config.json").read_text())
    del stored["eval"]["early_every_steps"]
    (run_dir / "config.json").write_text(json.dumps(stored))
    self.assertEqual(train(config, run_dir, resume=True, tensorboard=False)["step"], 768)
    straight = self.create_tempdir().full_path
    train(config, straight, tensorboard=False)
    self.assertEqual(read_metrics(straight), read_metrics(run_dir))

  def test_resume_of_a_run_made_before_the_network_options(self):
    """A run whose config.json predates network.state_dependent_std and
    network.normalize_observations resumes with their defaults, and only with those."""
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: row["iteration"] == 3)
    stored = json.loads((run_dir / "config.json").read_text())
    del stored["network"]["state_dependent_std"], stored["network"]["normalize_observations"]
    (run_dir / "config.json").write_text(json.dumps(stored))
    with self.assertRaisesRegex(UserError, r"network.state_dependent_std: False -> True"):
      train(tiny_config(**{"network.state_dependent_std": True}), run_dir, resume=True,
            tensorboard=False)
    agent, config, _ = rundirs.load_agent(run_dir, "latest")  # Loads with what it ran.
    self.assertFalse(config.network.state_dependent_std)
    self.assertTrue(agent.normalizer.enabled)
    self.assertEqual(train(tiny_config(), run_dir, resume=True, tensorboard=False)["step"], 768)

  def test_resume_of_a_run_made_with_fields_rlff_no_longer_has(self):
    """ppo.backend=torch and any runtime.learner_processes were autograd's update: such a run
    resumes; one made with the written-out update (ppo.backend=numpy) is refused by name."""
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: row["iteration"] == 3)
    stored = json.loads((run_dir / "config.json").read_text())
    stored["ppo"]["backend"], stored["runtime"]["learner_processes"] = "numpy", 2
    (run_dir / "config.json").write_text(json.dumps(stored))
    with self.assertRaisesRegex(UserError, r"ppo.backend: 'numpy' -> None"):
      train(tiny_config(), run_dir, resume=True, tensorboard=False)
    stored["ppo"]["backend"] = "torch"
    (run_dir / "config.json").write_text(json.dumps(stored))
    self.assertEqual(train(tiny_config(), run_dir, resume=True, tensorboard=False)["step"], 768)

  def test_trains_with_a_state_dependent_std_and_raw_observations(self):
    config = tiny_config(**{"network.state_dependent_std": True,
                            "network.normalize_observations": False, "ppo.entropy_coef": 0.01})
    run_dir = self.create_tempdir().full_path
    self.assertEqual(train(config, run_dir, tensorboard=False)["step"], 768)
    agent = final_agent_state(run_dir)
    self.assertEqual(tuple(agent["policy_mean.4.weight"].shape[:1]), (2,))  # Mean and std heads.
    torch.testing.assert_close(agent["normalizer.std"], torch.ones(5), rtol=0, atol=0)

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
    self.assertEqual([int(r["step"]) for r in read_metrics(run_dir)],
                     [128 * i for i in range(1, 7)])

  def test_finished_run_is_not_retrained(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False)
    before = (pathlib.Path(run_dir) / "metrics.csv").read_text()
    self.assertEqual(train(tiny_config(), run_dir, resume=True)["step"], 768)
    self.assertEqual((pathlib.Path(run_dir) / "metrics.csv").read_text(), before)




class GymnasiumTrainTest(absltest.TestCase):

  def test_resume_mid_episode_is_exact_on_a_gymnasium_task(self):
    config = tiny_config(task="Hopper-v5", alpha=10, **{"runtime.kind": "processes"})
    straight = self.create_tempdir().full_path
    train(config, straight, tensorboard=False)
    interrupted = self.create_tempdir().full_path
    train(config, interrupted, tensorboard=False, callback=lambda row: row["iteration"] == 3)
    train(config, interrupted, resume=True, tensorboard=False)
    rows = read_metrics(straight)
    self.assertEqual(rows, read_metrics(interrupted))
    self.assertTrue(any(r["train/episodes"] not in ("", "0") for r in rows))  # Episodes ended.

  def test_termination_switch_is_recorded_and_changes_training_only(self):
    run_dir = self.create_tempdir().full_path
    config = tiny_config(task="Hopper-v5", **{"gym.terminate_when_unhealthy": False})
    train(config, run_dir, tensorboard=False)
    stored = json.loads((pathlib.Path(run_dir) / "config.json").read_text())
    self.assertFalse(stored["gym"]["terminate_when_unhealthy"])
    rows = read_metrics(run_dir)
    self.assertEqual({r["train/episodes"] for r in rows}, {"0"})  # 768 steps: nothing ends.
    self.assertTrue(rows[-1]["eval/episode_return"])

class DataSafetyTest(absltest.TestCase):
  """What is on disk survives bad input and failures: each case checks the one-line error and
  that the files already there did not change."""

  def finished_run(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    train(tiny_config(), run_dir, tensorboard=False)
    return run_dir, (run_dir / "metrics.csv").read_text()

  def test_dangling_latest_resumes_from_the_newest_checkpoint_that_loads(self):
    run_dir, metrics = self.finished_run()
    (run_dir / "checkpoints" / "latest").write_text("ckpt-0000009999.pt\n")
    with self.assertRaisesRegex(UserError, "already holds a run; pass --resume"):
      train(tiny_config(), run_dir, tensorboard=False)
    with self.assertLogs("absl", "WARNING") as logs:
      result = train(tiny_config(), run_dir, resume=True, tensorboard=False)
    self.assertIn("resuming from ckpt-0000000768.pt", "\n".join(logs.output))
    self.assertEqual(result["step"], 768)
    self.assertEqual((run_dir / "metrics.csv").read_text(), metrics)

  def test_dangling_latest_without_a_loadable_checkpoint_refuses(self):
    run_dir, metrics = self.finished_run()
    for path in (run_dir / "checkpoints").glob("ckpt-*.pt"):
      path.write_bytes(b"truncated")
    (run_dir / "checkpoints" / "latest").write_text("ckpt-0000009999.pt\n")
    for resume in (False, True):
      with self.assertRaisesRegex(UserError, "holds a run's results .* --restart"):
        train(tiny_config(), run_dir, resume=resume, tensorboard=False)
    self.assertEqual((run_dir / "metrics.csv").read_text(), metrics)
    train(tiny_config(), run_dir, restart=True, tensorboard=False)  # On purpose: moved aside.
    moved = list(run_dir.parent.glob(f"{run_dir.name}.moved-*"))
    self.assertLen(moved, 1)
    self.assertEqual((moved[0] / "metrics.csv").read_text(), metrics)
    self.assertLen(read_metrics(run_dir), 6)

  def damaged_newest(self, damage):
    """A finished run whose newest checkpoint `damage(bytes) -> bytes` changed; its rows."""
    run_dir, _ = self.finished_run()
    expected = read_metrics(run_dir)
    newest = checkpoint.latest(run_dir / "checkpoints")
    self.assertEqual(newest.name, "ckpt-0000000768.pt")
    newest.write_bytes(damage(newest.read_bytes()))
    return run_dir, expected

  def test_a_checkpoint_with_flipped_bytes_or_cut_short_is_skipped_for_the_one_before(self):
    def flip(data):  # 64 bytes in the middle, each inverted.
      middle = len(data) // 2
      return data[:middle] + bytes(b ^ 0xFF for b in data[middle:middle + 64]) + data[middle + 64:]
    for name, damage in (("flipped", flip), ("truncated", lambda data: data[:len(data) // 2])):
      run_dir, expected = self.damaged_newest(damage)
      with self.assertLogs("absl", "WARNING") as logs:
        result = train(tiny_config(), run_dir, resume=True, tensorboard=False)
      text = "\n".join(logs.output)
      self.assertIn("ckpt-0000000768.pt fails its checksum", text, name)
      self.assertIn("resuming from ckpt-0000000512.pt, the newest checkpoint that passes", text)
      self.assertEqual(result["step"], 768)
      self.assertEqual(read_metrics(run_dir), expected, name)  # As the undisturbed run.
      self.assertTrue((run_dir / "checkpoints" / "ckpt-0000000768.pt.damaged").is_file())
      self.assertEqual(checkpoint.load(checkpoint.latest(run_dir / "checkpoints"))
                       ["progress"]["step"], 768)

  def test_with_no_checkpoint_passing_one_line_and_nothing_changed(self):
    run_dir, _ = self.finished_run()
    for path in (run_dir / "checkpoints").glob("ckpt-*.pt"):
      data = path.read_bytes()
      path.write_bytes(data[:-100] + bytes(100))  # Zeros over the end.
    before = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file() and p.name != ".lock"}
    with self.assertRaisesRegex(UserError, r"^checkpoint .*ckpt-0000000768.pt fails its checksum "
                                r"\(damaged or cut short\), and no earlier checkpoint in .* "
                                r"passes; nothing was changed"):
      train(tiny_config(), run_dir, resume=True, tensorboard=False)
    after = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file() and p.name != ".lock"}
    self.assertEqual(after, before)

  def test_resume_without_a_checkpoint_is_an_error(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    with self.assertRaisesRegex(UserError, "--resume: .* holds no run, no checkpoint"):
      train(tiny_config(), run_dir, resume=True, tensorboard=False)
    self.assertEqual([p.name for p in run_dir.iterdir()], [".lock"])  # Nothing else written.

  def test_run_dir_that_is_or_sits_under_a_file(self):
    path = pathlib.Path(self.create_tempdir().full_path) / "a-file"
    path.write_text("keep me")
    with self.assertRaisesRegex(UserError, "is a file, not a directory"):
      train(tiny_config(), path, tensorboard=False)
    with self.assertRaisesRegex(UserError, "a-file is a file, not a directory"):
      train(tiny_config(), path / "run", tensorboard=False)
    self.assertEqual(path.read_text(), "keep me")

  def test_non_finite_update_stops_with_the_last_good_checkpoint(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    real = ppo.update
    calls = []

    def update(*args, **kwargs):
      calls.append(1)
      metrics = real(*args, **kwargs)
      if len(calls) == 3:
        metrics["loss/value"] = float("nan")
      return metrics

    with mock.patch.object(ppo, "update", update):
      with self.assertRaisesRegex(UserError, r"iteration 3: non-finite loss/value after the "
                                  r"update; stopped, the last good checkpoint "
                                  r"\(ckpt-0000000256.pt\) is kept"):
        train(tiny_config(), run_dir, tensorboard=False)
    rows = read_metrics(run_dir)
    self.assertEqual([r["step"] for r in rows], ["128", "256"])
    self.assertNotIn("nan", (run_dir / "metrics.csv").read_text())
    self.assertEqual(checkpoint.latest(run_dir / "checkpoints").name, "ckpt-0000000256.pt")
    # The run goes on from there once the cause is gone.
    self.assertEqual(train(tiny_config(), run_dir, resume=True, tensorboard=False)["step"], 768)

  def test_a_checkpoint_write_that_fails_keeps_the_previous_one(self):
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    real = checkpoint._write_bytes
    writes = []

    def write(path, data):
      if path.name.startswith("ckpt-"):
        writes.append(path)
      if len(writes) == 2 and path.name.startswith("ckpt-"):  # The second: the disk is full.
        with open(path, "wb") as f:
          f.write(data[:100])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
      real(path, data)

    with mock.patch.object(checkpoint, "_write_bytes", write):
      with self.assertRaisesRegex(UserError, r"cannot write checkpoint .*ckpt-0000000256.pt: "
                                  r"No space left on device \(ENOSPC\); the previous "
                                  r"checkpoint is kept"):
        train(tiny_config(), run_dir, tensorboard=False)
    ckpt_dir = run_dir / "checkpoints"
    self.assertEqual(checkpoint.latest(ckpt_dir).name, "ckpt-0000000128.pt")
    self.assertEqual(list(ckpt_dir.glob("*.tmp")), [])
    self.assertEqual([r["step"] for r in read_metrics(run_dir)], ["128", "256"])
    checkpoint.load(checkpoint.latest(ckpt_dir))
    self.assertEqual(train(tiny_config(), run_dir, resume=True, tensorboard=False)["step"], 768)


if __name__ == "__main__":
  absltest.main()
