"""Deterministic evaluation: fixed seeds, the policy mean, the dense reward, repeatable."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.actor import build_actor
from rlff.agent.episodes import policy_mean, run_episodes
from rlff.agent.networks import Agent
from rlff.envs import make_batch, make_environment
from rlff.training.evaluation import eval_seeds


class EvaluationTest(absltest.TestCase):

  def test_same_returns_every_time_and_as_fresh_environments(self):
    torch.manual_seed(0)
    agent = Agent(5, 1, (8,), (8,))
    seeds = eval_seeds(3, 2)
    make_eval_env = lambda s: make_environment("cartpole-balance", s, alpha=1)
    actor = build_actor(lambda seeds: make_batch("cartpole-balance", seeds), lambda: agent, [0],
                        lambda seeds: make_batch("cartpole-balance", seeds, alpha=1))
    first = actor.evaluate(agent.policy_variables(), seeds)
    second = actor.evaluate(agent.policy_variables(), seeds)
    self.assertEqual(first, second)
    fresh = [make_eval_env(s) for s in seeds]
    returns = [e["return"] for e in first]
    np.testing.assert_array_equal(returns, run_episodes(fresh, policy_mean(agent)))
    self.assertNotEqual(returns[0], returns[1])  # Different start states.
    self.assertTrue(all(e["forward"] is None for e in first))  # cartpole has no such term.

  def test_on_a_gymnasium_task_an_episode_has_its_forward_sum(self):
    torch.manual_seed(0)
    agent = Agent(17, 6, (8,), (8,))
    actor = build_actor(lambda seeds: make_batch("HalfCheetah-v5", seeds), lambda: agent, [0],
                        lambda seeds: make_batch("HalfCheetah-v5", seeds, alpha=1))
    (episode,) = actor.evaluate(agent.policy_variables(), eval_seeds(3, 1))
    self.assertTrue(np.isfinite(episode["forward"]))
    self.assertNotEqual(episode["forward"], episode["return"])

  def test_seeds_never_meet_training_seeds(self):
    self.assertGreater(min(eval_seeds(0, 10)), 10_000 * 99)


if __name__ == "__main__":
  absltest.main()
