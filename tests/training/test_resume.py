"""What a run continues from, and what a resume may change (end to end: test_train.py)."""

import json
import os
import pathlib
import signal

from absl.testing import absltest, parameterized

from rlff.errors import UserError
from rlff.methods import registry
from rlff.training import checkpoint
from rlff.training.resume import RESUMABLE_CHANGES, checkpoint_to_resume, config_differences
from rlff.training.train import train
from tests.helpers import read_metrics, tiny_config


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


def train_until_killed(config, run_dir, iteration: int) -> int:
  """Trains in a forked child that SIGKILLs itself once `iteration` is done (no checkpoint at
  that moment; the rows past the last periodic one are left for the resume to cut back); the
  signal that ended it."""
  pid = os.fork()
  if pid == 0:  # The child: nothing of it survives but what it wrote to disk.
    try:
      def kill(row):
        if row["iteration"] == iteration:
          os.kill(os.getpid(), signal.SIGKILL)
      train(config, run_dir, tensorboard=False, callback=kill)
    finally:
      os._exit(1)
  _, status = os.waitpid(pid, 0)
  return os.WTERMSIG(status) if os.WIFSIGNALED(status) else -1


class EveryMethodResumesExactlyTest(parameterized.TestCase):
  """Every registered method and variant (a method added later included, with no new code),
  killed with SIGKILL mid-run after its own state exists (on Hopper-v5, whose episodes end
  within the run: a non-empty replay, heap or window, a trained D or reward model) and resumed
  from its last periodic checkpoint, writes the uninterrupted run's metrics.csv to the last
  digit. The run is a forked child of this test, so the kill costs no interpreter start. State
  a method keeps outside its checkpoint fails this."""

  @parameterized.named_parameters((name.replace("-", "_"), name) for name in (
      *registry.METHODS, *registry.VARIANTS))
  def test_killed_and_resumed_is_the_uninterrupted_run(self, name):
    fields = ({"method": name} if name in registry.METHODS
              else registry.variant_fields(name))
    config = lambda: tiny_config(**{"task": "Hopper-v5", "alpha": 5, "steps": 4 * 32 * 6,
                                    "eval.every_steps": 0, "checkpoint.every_steps": 256,
                                    **fields})
    straight = self.create_tempdir().full_path
    train(config(), straight, tensorboard=False)
    killed = self.create_tempdir().full_path
    # One iteration past the checkpoint at iteration 2.
    self.assertEqual(train_until_killed(config(), killed, iteration=3), signal.SIGKILL)
    self.assertLen(read_metrics(killed), 3)
    train(config(), killed, resume=True, tensorboard=False)
    self.assertEqual(read_metrics(killed), read_metrics(straight))


class InexactResumeTest(absltest.TestCase):
  """A resume that changes a field whose change is inexact says so once and records it."""

  def test_another_number_of_actors_is_warned_of_and_recorded_with_its_iteration(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: row["iteration"] == 2)
    with self.assertLogs(level="WARNING") as logs:
      train(tiny_config(**{"runtime.num_actors": 1}), run_dir, resume=True, tensorboard=False)
    warned = [line for line in logs.output if "runtime.num_actors changes from 2 to 1" in line]
    self.assertLen(warned, 1)
    self.assertIn("at iteration 2: the figures will differ from an uninterrupted run's",
                  warned[0])
    recorded = json.loads((pathlib.Path(run_dir) / "config.json").read_text())
    self.assertEqual(recorded["resumed_changes"],
                     [{"field": "runtime.num_actors", "old": 2, "new": 1, "iteration": 2}])

  def test_the_exact_changes_continue_as_the_uninterrupted_run(self):
    """Another runtime, its waits and restart budget, and the layout rule: the same figures."""
    straight = self.create_tempdir().full_path
    train(tiny_config(), straight, tensorboard=False)
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: row["iteration"] == 2)
    train(tiny_config(**{"runtime.kind": "processes", "runtime.max_restarts": 5,
                         "runtime.actor_timeout_s": 120.0, "runtime.connect_timeout_s": 10.0,
                         "runtime.layout": "fixed"}),
          run_dir, resume=True, tensorboard=False)
    self.assertEqual(read_metrics(run_dir), read_metrics(straight))

  def test_an_exact_change_is_neither_warned_of_nor_recorded(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(), run_dir, tensorboard=False, callback=lambda row: row["iteration"] == 2)
    train(tiny_config(**{"runtime.max_restarts": 5}), run_dir, resume=True, tensorboard=False)
    recorded = json.loads((pathlib.Path(run_dir) / "config.json").read_text())
    self.assertNotIn("resumed_changes", recorded)  # config.json as an uninterrupted run's.
    self.assertIn("runtime.max_restarts", RESUMABLE_CHANGES)
