"""The actor: rollouts of raw samples with clipped executed actions, the dense reward from each
step, finished episodes, and a state that resumes exactly (also re-split across actors)."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.actor import Actor, regroup_states
from rlff.agent.networks import Agent
from rlff.agent.rollout import Rollout
from rlff.envs import EnvironmentBatch, SparseReward
from rlff.envs.flatten import FlattenObservation
from tests.fakes import FakeEnvironment


class _RecordingEnv(FlattenObservation):
  """A flat fake environment that remembers the actions it was given."""

  def __init__(self, length, seed, alpha=3):
    super().__init__(SparseReward(FakeEnvironment(length, seed), alpha))
    self.applied = []

  def step(self, action):
    self.applied.append(np.array(action))
    return super().step(action)

  def reseed(self, seed):
    del seed


def make_actor(length=5, envs=2, init_log_std=1.0, seeds=(3, 4), agent=None):
  env_list = [_RecordingEnv(length, seed) for seed in seeds[:envs]]
  agent = agent or Agent(5, 1, (8,), (8,), init_log_std=init_log_std)
  actor = Actor(EnvironmentBatch(env_list), agent, list(seeds[:envs]))
  actor.policy_variables = agent.policy_variables()
  return actor, env_list


class ActorTest(absltest.TestCase):

  def test_episodes_carry_their_forward_sum_where_the_task_has_one(self):
    from rlff.envs import make_batch
    for task, finite in (("Hopper-v5", True), ("cartpole-balance", False)):
      batch = make_batch(task, [0, 1])
      obs_dim, act_dim = batch.observation_spec().shape[0], batch.action_spec().shape[0]
      actor = Actor(batch, Agent(obs_dim, act_dim, (8,), (8,)), [0, 1])
      out = Rollout.zeros(1100 if not finite else 200, 2, obs_dim, act_dim)
      episodes = actor.unroll(out)
      self.assertNotEmpty(episodes, task)
      self.assertEqual(all(np.isfinite(e["forward_return"]) for e in episodes), finite, task)

  def test_stores_the_raw_sample_and_steps_the_clipped_one(self):
    actor, envs = make_actor(init_log_std=1.0)  # sigma e: many samples leave [-1, 1].
    out = Rollout.zeros(8, 2, 5, 1)
    actor.unroll(out)
    raw = out.action[:, 0, 0]
    applied = np.array(envs[0].applied)[:, 0]
    self.assertTrue(np.any(np.abs(raw) > 1))
    np.testing.assert_array_equal(applied, np.clip(raw, -1, 1))

  def test_log_prob_is_the_agents_for_either_std(self):
    for state_dependent in (False, True):
      torch.manual_seed(0)
      agent = Agent(5, 1, (8,), (8,), init_log_std=0.3, state_dependent_std=state_dependent)
      if state_dependent:
        with torch.no_grad():
          agent.policy_mean[-1].weight.mul_(100.0)
      actor, _ = make_actor(agent=agent)
      out = Rollout.zeros(8, 2, 5, 1)
      actor.unroll(out)
      obs, action = torch.from_numpy(out.observation), torch.from_numpy(out.action)
      with torch.no_grad():
        want = agent.log_prob_normalized(agent.normalizer(obs), action)
      np.testing.assert_allclose(out.log_prob, want.numpy(), rtol=1e-4, atol=1e-4,
                                 err_msg=str(state_dependent))

  def test_rewards_episodes_and_dense_reward_from_the_timestep(self):
    actor, _ = make_actor(length=5)
    out = Rollout.zeros(12, 2, 5, 1)
    episodes = actor.unroll(out)
    self.assertLen(episodes, 4)  # Two episodes of 5 steps in each of 2 environments.
    np.testing.assert_array_equal(out.last[4], [1, 1])
    for e in episodes:
      self.assertEqual(e["length"], 5)
      self.assertAlmostEqual(e["dense_return"], e["sparse_return"], places=5)  # accumulate.
    self.assertGreater(out.dense_reward[:5, 0].sum(), 0)
    self.assertAlmostEqual(float(out.dense_reward[:5, 0].sum()), float(out.reward[:5, 0].sum()),
                           places=5)
    np.testing.assert_array_equal(out.reward[[0, 1, 3], 0], 0)  # alpha 3: windows end at 3, 5.

  def test_state_round_trip_continues_exactly(self):
    actor, _ = make_actor()
    actor.unroll(Rollout.zeros(3, 2, 5, 1))
    state = actor.save()
    first = Rollout.zeros(6, 2, 5, 1)
    actor.unroll(first)
    other, _ = make_actor()
    other.update(actor.policy_variables)  # The same policy, in a new actor.
    other.restore(state)
    second = Rollout.zeros(6, 2, 5, 1)
    other.unroll(second)
    for name in ("observation", "action", "log_prob", "reward", "dense_reward", "last"):
      np.testing.assert_array_equal(getattr(first, name), getattr(second, name), err_msg=name)

  def test_regroup_states_splits_per_environment(self):
    a, _ = make_actor(envs=2, seeds=(1, 2))
    b, _ = make_actor(envs=1, seeds=(3,))
    states = [a.save(), b.save()]
    regrouped = regroup_states(states, [1, 2])
    self.assertLen(regrouped[0]["envs"], 1)
    self.assertLen(regrouped[1]["envs"], 2)
    np.testing.assert_array_equal(regrouped[1]["obs"][1], states[1]["obs"][0])
    with self.assertRaisesRegex(ValueError, "states of 3 environments for a layout of 4"):
      regroup_states(states, [2, 2])


if __name__ == "__main__":
  absltest.main()
