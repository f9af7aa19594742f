"""Deterministic evaluation: fixed seeds, the policy mean, the dense reward, repeatable."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.episodes import policy_mean, run_episodes
from rlff.agent.networks import Agent
from rlff.envs import make_environment
from rlff.experiments.evaluation import Evaluator, eval_seeds


class EvaluationTest(absltest.TestCase):

  def test_same_returns_every_time_and_as_fresh_environments(self):
    torch.manual_seed(0)
    agent = Agent(5, 1, (8,), (8,))
    seeds = eval_seeds(3, 2)
    evaluator = Evaluator("cartpole-balance", seeds)
    first, second = evaluator(agent), evaluator(agent)
    self.assertEqual(first, second)
    fresh = [make_environment("cartpole-balance", s, alpha=1) for s in seeds]
    np.testing.assert_array_equal(first, run_episodes(fresh, policy_mean(agent)))
    self.assertNotEqual(first[0], first[1])  # Different start states.

  def test_seeds_never_meet_training_seeds(self):
    self.assertGreater(min(eval_seeds(0, 10)), 10_000 * 99)


if __name__ == "__main__":
  absltest.main()
