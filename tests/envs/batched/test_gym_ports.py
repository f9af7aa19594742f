"""Which Gymnasium environments have a port, and what the ports read from them."""

import gymnasium
from absl.testing import absltest

from rlff.envs.batched import gym_ports


class GymPortsTest(absltest.TestCase):

  def test_the_four_v5_tasks_have_ports(self):
    for task, port in (("HalfCheetah-v5", gym_ports.Planar), ("Hopper-v5", gym_ports.Planar),
                       ("Walker2d-v5", gym_ports.Planar), ("Humanoid-v5", gym_ports.Humanoid)):
      env = gymnasium.make(task).unwrapped
      self.assertIsInstance(gym_ports.port_for(env), port, task)

  def test_the_environments_own_settings_are_read(self):
    env = gymnasium.make("Hopper-v5", terminate_when_unhealthy=False, healthy_reward=2.5).unwrapped
    port = gym_ports.port_for(env)
    self.assertEqual((port.healthy_reward, port.terminate), (2.5, False))
    self.assertIsNotNone(port.state_range)  # Hopper's extra health check.

  def test_other_tasks_and_versions_have_none(self):
    self.assertIsNone(gym_ports.port_for(gymnasium.make("InvertedPendulum-v5").unwrapped))
    self.assertIsNone(gym_ports.port_for(gymnasium.make("Hopper-v4").unwrapped))


if __name__ == "__main__":
  absltest.main()
