"""Which dm_control tasks have a port, and that a port's observation keys are the task's."""

import numpy as np
from absl.testing import absltest
from dm_control.utils import rewards

from rlff.envs.batched import suite_ports
from rlff.envs.suite import load_dm_control


class PortsTest(absltest.TestCase):

  def test_the_paper_tasks_have_ports_with_their_observation_keys(self):
    for task, port in (("walker-walk", suite_ports.Walker), ("cheetah-run", suite_ports.Cheetah),
                       ("hopper-hop", suite_ports.Hopper),
                       ("humanoid-walk", suite_ports.Humanoid)):
      env = load_dm_control(task, 0)
      self.assertIs(suite_ports.port_for(env.task), port)
      self.assertEqual(tuple(env.observation_spec()), port.keys)

  def test_other_tasks_have_none(self):
    self.assertIsNone(suite_ports.port_for(load_dm_control("cartpole-balance", 0).task))

  def test_tolerance_of_scalars_is_dm_controls_on_each_number(self):
    x = np.random.default_rng(0).uniform(0.0, 2.0, 20_000)
    kwargs = {"bounds": (1.2, float("inf")), "margin": 0.6}
    expected = np.array([rewards.tolerance(np.float64(v), **kwargs) for v in x])
    np.testing.assert_array_equal(suite_ports._tolerance_of_scalars(x, **kwargs),
                                  expected)
    # Why it exists: the array path alone differs from the scalar one somewhere here.
    self.assertFalse(np.array_equal(rewards.tolerance(x, **kwargs), expected))

  def test_humanoid_pure_state_is_refused(self):
    env = load_dm_control("humanoid-run_pure_state", 0)
    with self.assertRaises(NotImplementedError):
      suite_ports.Humanoid(env.physics, env.task)


if __name__ == "__main__":
  absltest.main()
