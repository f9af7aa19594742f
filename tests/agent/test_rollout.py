"""The rollout format: field shapes and dtypes, and environment slices that are views."""

import numpy as np
from absl.testing import absltest

from rlff.agent.rollout import FIELDS, Rollout


class RolloutTest(absltest.TestCase):

  def test_zeros_shapes_and_dtypes(self):
    r = Rollout.zeros(4, 3, 5, 2)
    self.assertEqual(r.observation.shape, (4, 3, 5))
    self.assertEqual(r.action.shape, (4, 3, 2))
    self.assertEqual(r.reward.shape, (4, 3))
    self.assertEqual({getattr(r, name).dtype for name in FIELDS}, {np.dtype(np.float32)})
    self.assertEqual(r.num_steps, 12)

  def test_env_slice_writes_through(self):
    r = Rollout.zeros(4, 3, 5, 2)
    part = r.env_slice(1, 3)
    part.reward[...] = 1.0
    np.testing.assert_array_equal(r.reward[:, 0], 0)
    np.testing.assert_array_equal(r.reward[:, 1:], 1)


if __name__ == "__main__":
  absltest.main()
