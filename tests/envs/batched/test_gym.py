"""The batched physics path against Gymnasium's own environments (through rlff's adapter): the
same observations, rewards, discounts (0 on a fall, 1 at the time limit) and episode ends, bit
for bit, along random-action trajectories with early terminations and a time limit; exact
resume mid-episode."""

import numpy as np
from absl.testing import absltest, parameterized

from rlff.envs import EnvironmentBatch, batch_of, make_environment
from rlff.envs.batched.gym import GymBatch

_FIELDS = ("next_observation", "observation", "reward", "dense_reward", "discount", "last",
           "forward_reward")


def _pair(task, seeds=(3, 4), **kwargs):
  make = lambda: [make_environment(task, seed, **kwargs) for seed in seeds]
  sparsity = {k: v for k, v in kwargs.items() if k in ("alpha", "sparse_mode")}
  return EnvironmentBatch(make()), batch_of(make(), **sparsity)


def _actions(rng, spec, n):
  high = spec.maximum.astype(np.float32)
  return (np.clip(rng.uniform(-1.3, 1.3, (n, *spec.shape)), -1, 1) * high).astype(np.float32)


class GymBatchTest(parameterized.TestCase):

  @parameterized.parameters(("Hopper-v5", True, 300), ("Walker2d-v5", True, 300),
                            ("Humanoid-v5", True, 150), ("HalfCheetah-v5", True, 1003),
                            ("Hopper-v5", False, 1003))
  def test_identical_to_gymnasium(self, task, terminate, steps):
    reference, batch = _pair(task, alpha=4, terminate_when_unhealthy=terminate)
    self.assertIsInstance(batch, GymBatch)
    np.testing.assert_array_equal(reference.reset(), batch.reset())
    rng, spec = np.random.default_rng(0), reference.action_spec()
    falls = limits = 0
    for t in range(steps):
      actions = _actions(rng, spec, len(batch))
      a, b = reference.step(actions), batch.step(actions)
      for name in _FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name),
                                      err_msg=f"{task} step {t}: {name}")
      falls += int((b.last & (b.discount == 0)).sum())
      limits += int((b.last & (b.discount == 1)).sum())
    if steps > 1000:
      self.assertEqual((falls, limits), (0, 2))  # Time limits only.
    else:
      self.assertGreater(falls, 0)  # Random actions fall within a few dozen steps.

  def test_resumes_exactly_mid_episode(self):
    _, batch = _pair("Walker2d-v5", alpha=3)
    batch.reset()
    rng, spec = np.random.default_rng(2), batch.action_spec()
    for _ in range(7):
      batch.step(_actions(rng, spec, 2))
    state = batch.save()
    later = [batch.step(_actions(np.random.default_rng(t), spec, 2)) for t in range(40)]
    _, resumed = _pair("Walker2d-v5", seeds=(11, 12), alpha=3)
    resumed.reset()
    resumed.restore(state)
    for t, want in enumerate(later):
      got = resumed.step(_actions(np.random.default_rng(t), spec, 2))
      for name in _FIELDS:
        np.testing.assert_array_equal(getattr(want, name), getattr(got, name),
                                      err_msg=f"resumed step {t}: {name}")


if __name__ == "__main__":
  absltest.main()
