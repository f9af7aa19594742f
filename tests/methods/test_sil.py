"""PPO+SIL's replay and loss: returns by hand, the oldest steps out first, the loss zero where
no return beat the critic, an update that moves the agent toward its best steps, and state that
resumes exactly."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.networks import Agent
from rlff.methods.sil import SilReplay, sil_loss
from tests.methods.episodic import ACT, OBS, inputs, method_fields, rollout


def fields(**changes):
  return method_fields("sil", **changes)


def agent_and_optimizer(seed=0):
  torch.manual_seed(seed)
  agent = Agent(OBS, ACT, (8,), (8,))
  return agent, torch.optim.Adam(agent.parameters(), lr=1e-3)


class SilTest(absltest.TestCase):

  def test_an_episodes_returns_enter_when_it_ends_bootstrapped_at_a_time_limit(self):
    replay = SilReplay(OBS, ACT, 2, fields(), seed=0)
    r = rollout(t=6, every=4)
    replay.observe(inputs(r, value=2.0, gamma=0.5))
    self.assertEqual(replay.returns.shape[0], 8)  # Two episodes of 4 steps; two still running.
    # Env 0: rewards 0, 0, 0, 4 and V(s_T) = 2 (the time limit): R_0 = 0.5^3 (4 + 0.5 * 2).
    np.testing.assert_allclose(replay.returns[:4], [0.625, 1.25, 2.5, 5.0])
    terminated = SilReplay(OBS, ACT, 2, fields(), seed=0)
    terminated.observe(inputs(rollout(t=6, every=4, terminate=True), value=2.0, gamma=0.5))
    np.testing.assert_allclose(terminated.returns[:4], [0.5, 1.0, 2.0, 4.0])

  def test_the_oldest_steps_leave_first(self):
    replay = SilReplay(OBS, ACT, 2, fields(sil_buffer_steps=5), seed=0)
    r = rollout(t=8, every=4)
    replay.observe(inputs(r))
    self.assertEqual(replay.returns.shape[0], 5)
    np.testing.assert_array_equal(replay.observation[-1], r.observation[7, 1])

  def test_the_loss_is_zero_where_no_return_beats_the_critic(self):
    agent, _ = agent_and_optimizer()
    obs = torch.randn(5, OBS)
    with torch.no_grad():
      below = agent.value_normalized(obs) - 1.0
    policy_term, value_term = sil_loss(agent, obs, torch.randn(5, ACT), below, value_weight=0.5)
    self.assertEqual((float(policy_term.detach()), float(value_term.detach())), (0.0, 0.0))
    policy_term, value_term = sil_loss(agent, obs, torch.randn(5, ACT), below + 3.0,
                                       value_weight=0.5)
    self.assertAlmostEqual(float(value_term.detach()), 0.5 * 0.5 * 4.0, places=5)  # (R-V)+ = 2.

  def test_an_update_raises_the_likelihood_of_steps_that_beat_the_critic(self):
    agent, optimizer = agent_and_optimizer()
    replay = SilReplay(OBS, ACT, 2, fields(sil_loss_weight=1.0, sil_updates=20), seed=0)
    replay.observe(inputs(rollout(t=8, every=4), value=0.0))
    obs, act = torch.from_numpy(replay.observation), torch.from_numpy(replay.action)
    with torch.no_grad():
      before = agent.log_prob_normalized(obs, act).mean()
    metrics = replay.after_update(agent, optimizer, max_grad_norm=0.5)
    with torch.no_grad():
      after = agent.log_prob_normalized(obs, act).mean()
    self.assertGreater(float(after), float(before))
    self.assertGreater(metrics["sil/positive_share"], 0.0)

  def test_a_restored_replay_updates_as_the_original(self):
    runs = []
    for restore in (False, True):
      agent, optimizer = agent_and_optimizer()
      replay = SilReplay(OBS, ACT, 2, fields(), seed=3)
      replay.observe(inputs(rollout(t=6, every=4)))
      if restore:
        other = SilReplay(OBS, ACT, 2, fields(), seed=99)
        other.restore(replay.save())
        replay = other
      replay.observe(inputs(rollout(seed=1, t=6, every=4)))
      runs.append(replay.after_update(agent, optimizer, 0.5))
    self.assertEqual(runs[0], runs[1])


if __name__ == "__main__":
  absltest.main()
