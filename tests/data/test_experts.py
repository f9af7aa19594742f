"""Policy rollouts into demonstration sets: seeded episodes, recorded steps, their source."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.networks import Agent
from rlff.data import experts
from rlff.envs import make_environment

TASK = "cartpole-balance"


def agent():
  torch.manual_seed(0)
  env = make_environment(TASK, 0)
  return Agent(env.observation_spec().shape[0], env.action_spec().shape[0], (8,), (8,))


class ExpertsTest(absltest.TestCase):

  def test_expert_rollouts_replay_step_for_step(self):
    a = agent()
    data = experts.expert(a, TASK, episodes=2, seed=5, info={"run_dir": "r"})
    self.assertEqual(data.metadata["source"], {"kind": "expert", "seed": 5, "run_dir": "r"})
    self.assertEqual(data.metadata["episode_seeds"], experts.episode_seeds(5, 2))
    self.assertEqual(data.num_episodes, 2)
    # The first episode again, by hand: same start state, same actions, same rewards.
    env = make_environment(TASK, data.metadata["episode_seeds"][0])
    timestep = env.reset()
    act = experts.policy_actor(a)
    first = data.episode_slices()[0]
    for t in range(first.start, first.stop):
      np.testing.assert_array_equal(timestep.observation, data.observations[t])
      action = np.clip(act(timestep.observation, None, None), -1, 1).astype(np.float32)
      np.testing.assert_array_equal(action, data.actions[t])
      timestep = env.step(action)
      self.assertEqual(np.float32(timestep.reward), data.rewards[t])
    self.assertTrue(timestep.last())

  def test_noise_changes_the_actions_and_is_seeded(self):
    a = agent()
    plain = experts.policy_rollouts(a, TASK, 1, 0, {"kind": "checkpoint"})
    noisy = experts.policy_rollouts(a, TASK, 1, 0, {"kind": "noisy_expert"}, sigma=0.5)
    again = experts.policy_rollouts(a, TASK, 1, 0, {"kind": "noisy_expert"}, sigma=0.5)
    self.assertFalse(np.array_equal(plain.actions, noisy.actions))
    np.testing.assert_array_equal(noisy.actions, again.actions)


if __name__ == "__main__":
  absltest.main()
