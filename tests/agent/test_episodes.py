"""Whole episodes of a fixed policy: lockstep, clipped float32 actions, callbacks, step limit."""

import numpy as np
from absl.testing import absltest

from rlff.agent.episodes import policy_mean, run_batch_episodes, run_episodes
from rlff.agent.networks import Agent
from rlff.envs import EnvironmentBatch, SparseReward, make_batch, make_environment
from rlff.envs.flatten import FlattenObservation
from tests.fakes import FakeEnvironment


def envs(*lengths):
  return [FlattenObservation(SparseReward(FakeEnvironment(n, seed=n), 1)) for n in lengths]


class RunEpisodesTest(absltest.TestCase):

  def test_each_environment_plays_one_episode(self):
    seen = []
    returns = run_episodes(envs(3, 5), lambda obs: np.full((len(obs), 1), 7.0),
                           on_step=lambda i, obs, action, ts: seen.append((i, float(action[0]))))
    self.assertEqual(sorted(i for i, _ in seen), [0] * 3 + [1] * 5)
    self.assertTrue(all(a == 1.0 for _, a in seen))  # Clipped to the bounds.
    reference = envs(3, 5)
    for env, got in zip(reference, returns):
      env.reset()
      total, timestep = 0.0, None
      while timestep is None or not timestep.last():
        timestep = env.step(np.ones(1, np.float32))
        total += timestep.reward
      self.assertAlmostEqual(got, total)

  def test_observation_given_to_the_callback_is_the_one_acted_on(self):
    observed = []
    run_episodes(envs(4), lambda obs: np.zeros((1, 1)),
                 on_step=lambda i, obs, action, ts: observed.append(obs[-1]))
    self.assertEqual(observed, [0.0, -1.0, -2.0, -3.0])  # The fake's "a" key is -t.

  def test_max_steps(self):
    seen = []
    run_episodes(envs(10), lambda obs: np.zeros((1, 1)), max_steps=4,
                 on_step=lambda *args: seen.append(1))
    self.assertLen(seen, 4)

  def test_batch_episodes_count_each_environments_first_episode_only(self):
    act = lambda obs: np.full((len(obs), 1), 0.5)
    expected = run_episodes(envs(3, 5), act)
    np.testing.assert_array_equal(run_batch_episodes(EnvironmentBatch(envs(3, 5)), act), expected)

  def test_batch_episodes_on_the_batched_physics_match_the_stacks(self):
    agent = Agent(24, 6, (8,), (8,), init_log_std=0.0)
    act = policy_mean(agent)
    stacks = [make_environment("walker-walk", seed) for seed in (5, 6)]
    np.testing.assert_array_equal(run_batch_episodes(make_batch("walker-walk", [5, 6]), act),
                                  run_episodes(stacks, act))

  def test_policy_mean_is_the_agents_numpy_mean(self):
    agent = Agent(5, 1, (8,), (8,))
    obs = np.random.default_rng(0).normal(size=(3, 5)).astype(np.float32)
    policy = agent.numpy_policy()
    policy.load(agent.policy_variables())
    np.testing.assert_array_equal(policy_mean(agent)(obs), policy.mean(obs))


if __name__ == "__main__":
  absltest.main()
