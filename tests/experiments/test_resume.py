"""What a run continues from, and what a resume may change (end to end: test_train.py)."""

import json
import pathlib

from absl.testing import absltest

from rlff.errors import UserError
from rlff.experiments import checkpoint
from rlff.experiments.resume import RESUMABLE_CHANGES, checkpoint_to_resume, config_differences
from tests.helpers import tiny_config


def stored(**overrides) -> dict:
  """A config as config.json holds it."""
  return json.loads(tiny_config(**overrides).to_json())


class ConfigDifferencesTest(absltest.TestCase):

  def test_names_what_changed_and_skips_what_may(self):
    old = {"seed": 0, "ppo": {"epochs": 10, "learning_rate": 1e-3},
           "runtime": {"kind": "processes", "policy_lag": 0}, "steps": 100}
    new = {"seed": 0, "ppo": {"epochs": 5, "learning_rate": 1e-3},
           "runtime": {"kind": "ray", "policy_lag": 1}, "steps": 200, "alpha": 3}
    self.assertEqual(config_differences(old, new), [
        "alpha: None -> 3", "ppo.epochs: 10 -> 5", "runtime.policy_lag: 0 -> 1"])
    self.assertIn("runtime.kind", RESUMABLE_CHANGES)
    self.assertNotIn("runtime.policy_lag", RESUMABLE_CHANGES)  # It changes what is learned.


class CheckpointToResumeTest(absltest.TestCase):

  def run_dir(self, with_checkpoint: bool = True) -> pathlib.Path:
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    (run_dir / "config.json").write_text(json.dumps(stored()))
    if with_checkpoint:
      checkpoint.save(run_dir / "checkpoints", 128, {"progress": {"step": 128}})
    return run_dir

  def test_a_new_run_starts_at_step_zero(self):
    self.assertIsNone(checkpoint_to_resume(pathlib.Path(self.create_tempdir().full_path),
                                           stored(), resume=False))

  def test_resume_finds_the_newest_checkpoint(self):
    run_dir = self.run_dir()
    self.assertEqual(checkpoint_to_resume(run_dir, stored(), resume=True).name,
                     "ckpt-0000000128.pt")

  def test_a_run_is_not_overwritten_by_a_new_start(self):
    with self.assertRaisesRegex(UserError, "already holds a run; pass --resume"):
      checkpoint_to_resume(self.run_dir(), stored(), resume=False)

  def test_resume_without_a_checkpoint(self):
    with self.assertRaisesRegex(UserError, "holds no run, no checkpoint to continue from"):
      checkpoint_to_resume(self.run_dir(with_checkpoint=False), stored(), resume=True)
    run_dir = self.run_dir(with_checkpoint=False)
    (run_dir / "metrics.csv").write_text("step\n128\n")
    with self.assertRaisesRegex(UserError, "only metrics of a run that died before its first"):
      checkpoint_to_resume(run_dir, stored(), resume=True)

  def test_a_resume_may_not_change_what_is_learned(self):
    run_dir = self.run_dir()
    self.assertIsNotNone(checkpoint_to_resume(run_dir, stored(steps=10_000), resume=True))
    self.assertIsNotNone(checkpoint_to_resume(run_dir, stored(**{"runtime.kind": "ray"}),
                                              resume=True))
    with self.assertRaisesRegex(UserError, r"different config \(runtime.policy_lag: 0 -> 1\)"):
      checkpoint_to_resume(run_dir, stored(**{"runtime.policy_lag": 1}), resume=True)


if __name__ == "__main__":
  absltest.main()
