"""One iteration, read end to end: collect, update, the metrics row, evaluation when due."""

import math
import pathlib

import numpy as np
from absl.testing import absltest

from rlff.runtime import make_runtime
from rlff.training import build, iteration
from rlff.training.config import resolve
from rlff.training.metrics import MetricsLogger
from tests.helpers import read_metrics, tiny_config


class IterationTest(absltest.TestCase):

  def test_an_iteration_counts_its_steps_writes_its_row_and_evaluates_when_due(self):
    config = resolve(tiny_config(**{"eval.every_steps": 256}))
    learner, dims, _ = build.learner_for(config, compile_may_fall_back=True)
    runtime = make_runtime("inprocess", build.actor_plan(config, *dims))
    run_dir = pathlib.Path(self.create_tempdir().full_path)
    logger = MetricsLogger(run_dir, tensorboard=False)
    run = iteration.Run(config, run_dir, learner, runtime, logger, state=None)
    runtime.start(learner.policy_variables())
    try:
      rows = [run.iteration() for _ in range(2)]
    finally:
      runtime.close()
      logger.close()
    batch = config.ppo.num_envs * config.ppo.unroll_length
    self.assertEqual([(r["step"], r["iteration"]) for r in rows], [(batch, 1), (2 * batch, 2)])
    self.assertTrue(math.isfinite(rows[0]["eval/episode_return"]))  # A new run's first is due.
    self.assertGreater(run.progress.next_eval, rows[0]["step"])
    self.assertEqual([int(r["step"]) for r in read_metrics(run_dir)], [batch, 2 * batch])

  def test_episode_means_and_what_went_non_finite(self):
    row = iteration._episode_metrics([{"dense_return": 1.0, "sparse_return": 0.0, "length": 4},
                                      {"dense_return": 3.0, "sparse_return": 2.0, "length": 6}])
    self.assertEqual(row, {"train/episodes": 2, "train/episode_return": 2.0,
                           "train/episode_return_sparse": 1.0, "train/episode_length": 5.0})
    self.assertEqual(iteration._episode_metrics([]), {"train/episodes": 0})
    config = resolve(tiny_config())
    learner, _, _ = build.learner_for(config, compile_may_fall_back=True)
    self.assertEqual(iteration._non_finite({"loss/value": np.nan, "loss/policy": 0.1}, learner),
                     "loss/value")
    self.assertEqual(iteration._non_finite({"loss/value": 0.2}, learner), "")


if __name__ == "__main__":
  absltest.main()
