"""SAC experts (Stable-Baselines3 on rlff's dense stack): Gymnasium's view of a task tells a
fall from a time limit, a job stopped between chunks continues where it was, and its expert
records demonstrations whose metadata says which learner, checkpoint and seed made them."""

import csv
import os
import tempfile
from unittest import mock

import numpy as np
from absl.testing import absltest

from rlff.data import demos, experts, sac_experts
from rlff.errors import UserError
from rlff.envs import make_environment

TINY = {"learning_starts": 50, "buffer_size": 2000, "batch_size": 32,
        "policy_kwargs": {"net_arch": [16, 16]}}


def curve(run_dir):
  with open(f"{run_dir}/curve.csv", newline="") as f:
    return list(csv.DictReader(f))


class GymnasiumViewTest(absltest.TestCase):

  def test_a_fall_terminates_and_a_time_limit_truncates(self):
    env = sac_experts.gymnasium_view("Hopper-v5", 0)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(1000):
      _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
      if terminated or truncated:
        break
    self.assertTrue(terminated)
    self.assertFalse(truncated)
    env = sac_experts.gymnasium_view("cartpole-balance", 0)
    obs, _ = env.reset(seed=1)
    self.assertEqual(obs.dtype, np.float32)
    for step in range(1, 1001):  # noqa: B007  (read after the loop)
      _, _, terminated, truncated, _ = env.step(np.zeros(1, np.float32))
      if terminated or truncated:
        break
    self.assertEqual((step, terminated, truncated), (1000, False, True))


class SacExpertTest(absltest.TestCase):

  def test_resumes_between_chunks_and_records_its_source(self):
    run_dir = self.create_tempdir().full_path
    temporary = self.create_tempdir().full_path
    with mock.patch.object(tempfile, "tempdir", temporary):
      sac_experts.train("cartpole-balance", run_dir, steps=200, chunk=100, eval_episodes=1,
                        hyperparameters=TINY)
    self.assertEqual(os.listdir(temporary), [])  # No logger directory left behind.
    self.assertEqual([int(r["step"]) for r in curve(run_dir)], [100, 200])
    # Started again with a larger budget (as after a stopped session): it continues.
    best = sac_experts.train("cartpole-balance", run_dir, steps=300, chunk=100,
                             eval_episodes=1, hyperparameters=TINY)
    self.assertEqual([int(r["step"]) for r in curve(run_dir)], [100, 200, 300])
    self.assertEqual(best["steps"], 300)
    self.assertAlmostEqual(best["best_eval"], max(float(r["eval_mean"]) for r in curve(run_dir)),
                           places=2)
    act, info, task = sac_experts.load_actor(run_dir, "latest")
    self.assertEqual(task, "cartpole-balance")
    self.assertEqual((info["learner"], info["step"], info["training_seed"]), ("sac", 300, 0))
    data = experts.expert_of(act, task, episodes=1, seed=4, info=info)
    path = demos.save(f"{run_dir}/set.npz", data)
    loaded = demos.load(path, make_environment(task, 0), task)
    self.assertEqual(loaded.metadata["source"]["learner"], "sac")
    self.assertEqual(loaded.metadata["source"]["seed"], 4)
    self.assertTrue(loaded.metadata["source"]["checkpoint"].endswith("model.zip"))
    self.assertTrue(sac_experts.is_sac_expert(run_dir))

  def test_without_its_buffer_it_refills_before_training_on(self):
    """A directory carried to another machine without replay.pkl: no update until
    learning_starts new steps are in the buffer (50 of TINY's chunk of 100 here)."""
    import stable_baselines3
    run_dir = self.create_tempdir().full_path
    sac_experts.train("cartpole-balance", run_dir, steps=100, chunk=100, eval_episodes=1,
                      hyperparameters=TINY)
    updates = lambda: stable_baselines3.SAC.load(f"{run_dir}/model.zip")._n_updates
    first = updates()
    os.remove(f"{run_dir}/replay.pkl")
    sac_experts.train("cartpole-balance", run_dir, steps=200, chunk=100, eval_episodes=1,
                      hyperparameters=TINY)
    self.assertEqual(updates() - first, 100 - TINY["learning_starts"])
    self.assertEqual([int(r["step"]) for r in curve(run_dir)], [100, 200])

  def test_stops_at_its_hours_over_every_job_that_continued_it(self):
    run_dir = self.create_tempdir().full_path
    sac_experts.train("cartpole-balance", run_dir, steps=100, chunk=100, eval_episodes=1,
                      hyperparameters=TINY)
    spent = float(curve(run_dir)[-1]["wall_seconds"]) / 3600
    # A budget the first job already spent: the next adds no chunk, whatever steps it asks.
    done = sac_experts.train("cartpole-balance", run_dir, steps=300, chunk=100,
                             eval_episodes=1, hyperparameters=TINY, hours=spent)
    self.assertEqual((done["steps"], len(curve(run_dir))), (100, 1))
    # Hours left: it trains on, one chunk at a time, to its steps.
    done = sac_experts.train("cartpole-balance", run_dir, steps=300, chunk=100,
                             eval_episodes=1, hyperparameters=TINY, hours=spent + 1.0)
    self.assertEqual([int(r["step"]) for r in curve(run_dir)], [100, 200, 300])

  def test_another_task_in_the_same_directory_is_refused(self):
    run_dir = self.create_tempdir().full_path
    sac_experts.train("cartpole-balance", run_dir, steps=60, chunk=60, eval_episodes=1,
                      hyperparameters=TINY)
    with self.assertRaisesRegex(UserError, "holds a cartpole-balance expert"):
      sac_experts.train("walker-walk", run_dir, steps=60)


if __name__ == "__main__":
  absltest.main()
