"""A small learning check: PPO on cheetah-run improves clearly within 60k steps (~1 minute).

Full learning figures (1M steps, several seeds) are benchmarks recorded in BUILD_NOTES.md.
"""

from absl.testing import absltest

from rlff.training.train import train
from tests.helpers import read_metrics, tiny_config


class LearningTest(absltest.TestCase):

  def test_ppo_learns_cheetah_run(self):
    config = tiny_config(**{
        "task": "cheetah-run", "steps": 60_000, "ppo.num_envs": 8, "ppo.unroll_length": 128,
        "ppo.epochs": 10, "ppo.num_minibatches": 4, "runtime.kind": "processes",
        "eval.every_steps": 20_000, "eval.episodes": 3})
    run_dir = self.create_tempdir().full_path
    train(config, run_dir, tensorboard=False)
    evals = [float(r["eval/episode_return"]) for r in read_metrics(run_dir)
             if r["eval/episode_return"]]
    # A random or untrained policy scores below 20 on cheetah-run. One seed's curve this short
    # is noisy (it may peak and fall back), so the test asks that it rose well above that.
    self.assertLess(evals[0], 20.0)
    self.assertGreater(max(evals[1:]), 60.0, evals)


if __name__ == "__main__":
  absltest.main()
