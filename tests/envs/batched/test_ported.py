"""What the two batched families share: only rlff's stacks are taken, and the counters that
live in arrays while stepping are the stacks' own again whenever a state leaves."""

import numpy as np
from absl.testing import absltest

from rlff.envs import SuiteEnvironment, make_environment
from rlff.envs.batched import batch_of
from rlff.envs.batched.ported import PortedBatch, stack_layers
from rlff.envs.sparse import SparseReward


class PortedTest(absltest.TestCase):

  def test_only_rlffs_stacks_are_taken(self):
    env = make_environment("walker-walk", 0, alpha=3)
    sparse, inner = stack_layers(env, SuiteEnvironment)
    self.assertIsInstance(sparse, SparseReward)
    self.assertIsInstance(inner, SuiteEnvironment)
    self.assertIsNone(stack_layers(env.environment, SuiteEnvironment))  # Not flat: not taken.

  def test_counters_are_written_back_before_a_state_leaves(self):
    envs = [make_environment("walker-walk", seed, alpha=3) for seed in (0, 1)]
    batch = batch_of(envs, alpha=3)
    self.assertIsInstance(batch, PortedBatch)
    batch.reset()
    for _ in range(5):
      batch.step(np.zeros((2, 6), np.float32))
    states = batch.save()
    for state in states:
      self.assertEqual(state["inner"]["steps"], 5)  # SparseReward's own counter ...
      self.assertEqual(state["inner"]["inner"]["step_count"], 5)  # ... and dm_control's.


if __name__ == "__main__":
  absltest.main()
