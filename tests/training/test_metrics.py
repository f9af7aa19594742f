"""metrics.csv: stable columns from the registry, unknown metrics refused, resume truncation."""

import csv
import pathlib

from absl.testing import absltest

from rlff.training.metrics import MetricsLogger, columns
from rlff.methods import registry


def rows(run_dir):
  with open(pathlib.Path(run_dir) / "metrics.csv", newline="") as f:
    return list(csv.DictReader(f))


class MetricsTest(absltest.TestCase):

  def test_columns_include_every_methods_terms(self):
    for name in (*registry.metric_names(), "disc/loss", "reward/env", "eval/episode_return"):
      self.assertIn(name, columns())

  def test_rows_and_unknown_metrics(self):
    run_dir = self.create_tempdir().full_path
    logger = MetricsLogger(run_dir, tensorboard=False)
    logger.write({"step": 10, "iteration": 1, "loss/value": 0.125})
    with self.assertRaisesRegex(KeyError, "reward/nope"):
      logger.write({"step": 20, "reward/nope": 1.0})
    logger.close()
    self.assertEqual(rows(run_dir)[0]["loss/value"], "0.125")
    self.assertEqual(rows(run_dir)[0]["disc/loss"], "")

  def test_resume_cuts_back_to_the_start_step(self):
    run_dir = self.create_tempdir().full_path
    logger = MetricsLogger(run_dir, tensorboard=False)
    for step in (10, 20, 30):
      logger.write({"step": step, "iteration": step // 10})
    logger.close()
    MetricsLogger(run_dir, start_step=20, tensorboard=False).close()
    self.assertEqual([r["step"] for r in rows(run_dir)], ["10", "20"])


if __name__ == "__main__":
  absltest.main()
