"""The method object the learner is handed, end to end: every method's terms logged, D on
executed actions, the entropy setting recorded, exact resume with a discriminator."""

import json
import math
import pathlib
from unittest import mock

import numpy as np
import torch
from absl.testing import absltest, parameterized

from rlff.data import demos
from rlff.failures import generators
from rlff.training import checkpoint
from rlff.errors import UserError
from rlff.training.train import train
from rlff.methods.discriminator import DiscriminatorTrainer
from tests.helpers import read_metrics, tiny_config


class MethodsTest(parameterized.TestCase):

  def setUp(self):
    super().setUp()
    directory = pathlib.Path(self.create_tempdir().full_path)
    self.demos = str(demos.save(directory / "expert.npz",
                                generators.random_policy("cartpole-balance", 2, seed=3)))

  def config(self, method, **overrides):
    return tiny_config(**{"method": method, "alpha": 5, "demos.path": self.demos, **overrides})

  @parameterized.parameters("ppo", "rlff", "pofd", "gail", "ppo-bonus")
  def test_short_run_logs_every_term(self, method):
    run_dir = self.create_tempdir().full_path
    result = train(self.config(method), run_dir, tensorboard=False)
    self.assertEqual(result["step"], 768)
    last = read_metrics(run_dir)[-1]
    uses_disc = method not in ("ppo", "ppo-bonus")
    for key in ("disc/loss", "disc/accuracy_policy", "disc/accuracy_reference",
                "disc/log_d_p10", "disc/log_d_p50", "disc/log_d_p90", "reward/disc_bonus",
                "reward/disc_bonus_scale_ratio"):
      self.assertEqual(bool(last[key]), uses_disc, f"{method}: {key}")
    for key in ("reward/advantage_bonus", "reward/advantage_bonus_std", "loss/aux_value",
                "reward/advantage_bonus_first_tenth", "reward/advantage_bonus_last_tenth"):
      self.assertEqual(bool(last[key]), method == "rlff", f"{method}: {key}")
    self.assertEqual(bool(last["reward/constant_bonus"]), method == "ppo-bonus")
    self.assertTrue(last["reward/env"])
    stored = json.loads((pathlib.Path(run_dir) / "config.json").read_text())
    self.assertEqual(stored["ppo"]["entropy_coef"], 0.01 if method == "rlff" else 0.0)
    if uses_disc:
      self.assertLessEqual(float(last["disc/log_d_p10"]), float(last["disc/log_d_p90"]))
      self.assertBetween(float(last["disc/accuracy_policy"]), 0.0, 1.0)

  def test_the_entropy_setting_is_recorded_for_every_arm(self):
    for method in ("ppo", "rlff", "pofd", "gail", "ppo-bonus"):
      run_dir = self.create_tempdir().full_path
      train(self.config(method, **{"ppo.entropy_coef": 0.005, "steps": 128}), run_dir,
            tensorboard=False)
      stored = json.loads((pathlib.Path(run_dir) / "config.json").read_text())
      self.assertEqual(stored["ppo"]["entropy_coef"], 0.005, method)

  def test_resume_with_discriminator_is_exact(self):
    config = self.config("rlff")
    straight = self.create_tempdir().full_path
    train(config, straight, tensorboard=False)
    interrupted = self.create_tempdir().full_path
    train(config, interrupted, tensorboard=False, callback=lambda row: row["iteration"] == 2)
    train(config, interrupted, resume=True, tensorboard=False)
    self.assertEqual(read_metrics(straight), read_metrics(interrupted))
    a = checkpoint.load(checkpoint.latest(pathlib.Path(straight) / "checkpoints"))
    b = checkpoint.load(checkpoint.latest(pathlib.Path(interrupted) / "checkpoints"))
    d_of = lambda state: state["learner"]["relabeller"]["discriminator"]["discriminator"]
    for key, value in d_of(a).items():
      torch.testing.assert_close(value, d_of(b)[key], rtol=0, atol=0)

  def test_rlff_with_every_new_form_logs_and_resumes_exactly(self):
    # Hopper-v5 under a new policy falls within tens of steps: its own failed episodes enter
    # the failure set from the first rollouts (and some are cut by the resume mid-episode).
    # With them a state-only D with label smoothing, the potential form, the centred term.
    config = tiny_config(**{
        "task": "Hopper-v5", "method": "rlff", "alpha": 5, "failures.own_episodes": True,
        "discriminator.state_only": True, "discriminator.label_smoothing": 0.1,
        "shaping.failure_term": "potential", "shaping.advantage_form": "centred",
        "shaping.beta": 0.5})
    straight, interrupted = (self.create_tempdir().full_path for _ in range(2))
    train(config, straight, tensorboard=False)
    train(config, interrupted, tensorboard=False, callback=lambda row: row["iteration"] == 3)
    train(config, interrupted, resume=True, tensorboard=False)
    rows = read_metrics(straight)
    self.assertEqual(rows, read_metrics(interrupted))
    shares = [float(row["failures/own_share"]) for row in rows]
    self.assertGreater(shares[-1], 0.0)
    self.assertEqual(shares, sorted(shares))  # Own pairs only ever replace the paper's.
    self.assertGreater(float(rows[-1]["failures/own_episodes"]), 0)
    for row in rows:  # Both terms logged every iteration, the potential one from D(s, s').
      self.assertTrue(math.isfinite(float(row["reward/advantage_bonus"])))
      self.assertTrue(math.isfinite(float(row["reward/disc_bonus"])))

  def test_the_discriminator_sees_the_executed_action(self):
    seen = []
    original = DiscriminatorTrainer.update

    def spy(trainer, policy_obs, policy_act, ref_obs, ref_act):
      seen.append(policy_act.clone())
      return original(trainer, policy_obs, policy_act, ref_obs, ref_act)

    run_dir = self.create_tempdir().full_path
    with mock.patch.object(DiscriminatorTrainer, "update", spy):
      train(self.config("rlff", **{"network.init_log_std": 1.0, "steps": 128}), run_dir,
            tensorboard=False)
    actions = torch.cat(seen)
    self.assertLessEqual(actions.abs().max().item(), 1.0)  # sigma = e: raw samples leave [-1, 1].
    self.assertGreater((actions.abs() == 1.0).float().mean().item(), 0.2)  # Clipped ones.

  def test_reference_for_another_task_fails_before_training(self):
    other = pathlib.Path(self.create_tempdir().full_path) / "other.npz"
    demos.save(other, generators.random_policy("cartpole-swingup", 1, seed=0))
    run_dir = pathlib.Path(self.create_tempdir().full_path) / "run"
    with self.assertRaisesRegex(UserError,
                                "recorded on task cartpole-swingup, not cartpole-balance"):
      train(self.config("pofd", **{"demos.path": str(other)}), run_dir)
    self.assertFalse(run_dir.exists())  # Nothing was written.

  def test_gail_trains_on_the_dense_reward(self):
    run_dir = self.create_tempdir().full_path
    train(self.config("gail", **{"shaping.env_reward_coef": 1.0}), run_dir, tensorboard=False)
    rows = read_metrics(run_dir)
    # alpha=5 makes the sparse reward zero on 4 of 5 steps; gail's env term is the dense one,
    # so its mean is never the sparse one's (which ppo logs for the same task).
    ppo_dir = self.create_tempdir().full_path
    train(self.config("ppo"), ppo_dir, tensorboard=False)
    self.assertNotEqual(rows[0]["reward/env"], read_metrics(ppo_dir)[0]["reward/env"])
    self.assertTrue(np.isfinite(float(rows[-1]["loss/value"])))

  def test_scaling_after_shaping(self):
    """Scaling r' rather than r changes nothing for ppo (r' = r) and gives rlff's terms the raw
    env reward to meet."""
    def rows(method, **overrides):  # Two iterations and one evaluation: what is compared.
      run_dir = self.create_tempdir().full_path
      train(self.config(method, steps=256, **overrides), run_dir, tensorboard=False)
      return read_metrics(run_dir)
    after = {"ppo.scale_after_shaping": True}
    # reward/env is logged in the units the shaping sees: raw when scaling comes after.
    drop = lambda rs: [{k: v for k, v in r.items()
                        if not k.startswith("perf/") and k not in ("reward/env", "time")}
                       for r in rs]
    self.assertEqual(drop(rows("ppo")), drop(rows("ppo", **after)))
    raw = rows("ppo", **{"ppo.scale_rewards": False})[0]["reward/env"]
    self.assertEqual(rows("rlff", **after)[0]["reward/env"], raw)
    self.assertNotEqual(rows("rlff")[0]["reward/env"], raw)


if __name__ == "__main__":
  absltest.main()
