"""Observation flattening: one float32 vector in the spec's order, with its recorded layout."""

import numpy as np
from absl.testing import absltest

from rlff.envs import FlattenObservation, make_environment
from rlff.envs.flatten import observation_layout
from tests.fakes import FakeEnvironment


class FlattenTest(absltest.TestCase):

  def test_float32_vector_in_spec_order(self):
    env = FlattenObservation(FakeEnvironment(3))
    self.assertEqual(env.layout, [("b", 4), ("a", 1)])
    self.assertEqual(env.observation_spec().shape, (5,))
    obs = env.step(None).observation
    self.assertEqual(obs.dtype, np.float32)
    np.testing.assert_array_equal(obs, [1, 1, 1, 1, -1])

  def test_walker_layout(self):
    env = make_environment("walker-walk", seed=0)
    self.assertEqual(env.layout, [("orientations", 14), ("height", 1), ("velocity", 9)])
    obs = env.reset().observation
    self.assertEqual(obs.shape, (24,))
    raw = env.environment.environment.task.get_observation(env.physics)
    np.testing.assert_allclose(obs, np.concatenate([np.ravel(raw[k]) for k, _ in env.layout]),
                               rtol=1e-6)
    self.assertEqual(observation_layout(env.environment.observation_spec()), env.layout)


if __name__ == "__main__":
  absltest.main()
