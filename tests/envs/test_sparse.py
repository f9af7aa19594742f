"""The sparse reward wrapper, as properties over many episodes and alphas."""

import numpy as np
from absl.testing import absltest, parameterized

from rlff.envs import SparseReward, make_environment
from rlff.envs.sparse import SparseRewardBatch, sparse_reward, sparse_rewards
from rlff.errors import UserError
from tests.fakes import FakeEnvironment


def run_episode(env):
  env.reset()
  sparse, dense = [], []
  while True:
    timestep = env.step(np.zeros(1))
    sparse.append(timestep.reward)
    dense.append(env.dense_reward)
    if timestep.last():
      return np.array(sparse), np.array(dense)


class AccumulateTest(parameterized.TestCase):

  @parameterized.product(alpha=[1, 2, 3, 7, 10, 15, 20, 50], length=[1, 9, 10, 30, 101])
  def test_sparse_return_equals_dense_and_rewards_only_on_window_ends(self, alpha, length):
    env = SparseReward(FakeEnvironment(length, seed=alpha * 1000 + length), alpha)
    for _ in range(3):
      sparse, dense = run_episode(env)
      self.assertLen(sparse, length)
      np.testing.assert_allclose(sparse.sum(), dense.sum(), rtol=1e-12)
      steps = np.arange(1, length + 1)
      allowed = (steps % alpha == 0) | (steps == length)
      self.assertTrue(np.all(sparse[~allowed] == 0.0))
      for end in np.flatnonzero(allowed):  # Each delivery is the sum since the last one.
        previous = np.flatnonzero(allowed[:end])
        start = previous[-1] + 1 if previous.size else 0
        self.assertAlmostEqual(sparse[end], dense[start:end + 1].sum(), places=12)

  def test_alpha_one_is_the_identity(self):
    sparse, dense = run_episode(SparseReward(FakeEnvironment(50), 1))
    np.testing.assert_array_equal(sparse, dense)

  def test_early_termination_delivers_what_accumulated(self):
    sparse, dense = run_episode(SparseReward(FakeEnvironment(100, terminate_at=23), 10))
    self.assertLen(sparse, 23)
    self.assertAlmostEqual(sparse[-1], dense[20:].sum())
    self.assertAlmostEqual(sparse.sum(), dense.sum())

  def test_accumulator_does_not_leak_across_episodes(self):
    env = SparseReward(FakeEnvironment(15), 10)
    run_episode(env)
    sparse, dense = run_episode(env)
    self.assertAlmostEqual(sparse[9], dense[:10].sum())

  def test_suite_task(self):
    env = make_environment("cartpole-balance", seed=0, alpha=7)
    env.reset()
    sparse, dense = [], []
    spec = env.action_spec()
    rng = np.random.default_rng(0)
    while True:
      timestep = env.step(rng.uniform(spec.minimum, spec.maximum))
      sparse.append(timestep.reward)
      dense.append(env.dense_reward)
      if timestep.last():
        break
    self.assertLen(sparse, 1000)
    self.assertAlmostEqual(sum(sparse), sum(dense), places=6)
    steps = np.arange(1, 1001)
    self.assertTrue(np.all(np.asarray(sparse)[(steps % 7 != 0) & (steps != 1000)] == 0))


class SampleTest(parameterized.TestCase):

  @parameterized.parameters(1, 3, 10)
  def test_only_every_alpha_th_instantaneous_reward(self, alpha):
    sparse, dense = run_episode(SparseReward(FakeEnvironment(47), alpha, mode="sample"))
    expected = np.where(np.arange(1, 48) % alpha == 0, dense, 0.0)
    np.testing.assert_array_equal(sparse, expected)


class ValidationTest(parameterized.TestCase):

  @parameterized.parameters(0, -1, 1.5, True, "3")
  def test_bad_alpha(self, alpha):
    with self.assertRaisesRegex(UserError, "alpha must be an integer >= 1"):
      SparseReward(FakeEnvironment(5), alpha)

  @parameterized.parameters("accumulate", "sample")
  def test_batch_form_is_the_scalar_form_elementwise(self, mode):
    rng = np.random.default_rng(0)
    n, alpha = 6, 3
    accumulated = np.zeros(n)
    scalar = [0.0] * n
    for step in range(1, 20):
      dense = rng.uniform(0, 1, n)
      last = rng.uniform(size=n) < 0.1
      reward, accumulated = sparse_rewards(dense, accumulated, np.full(n, step), alpha, mode,
                                           last)
      for i in range(n):
        expected, scalar[i] = sparse_reward(float(dense[i]), scalar[i], step, alpha, mode,
                                            bool(last[i]))
        self.assertEqual(reward[i], expected)
        self.assertEqual(accumulated[i], scalar[i])

  def test_bad_mode(self):
    with self.assertRaisesRegex(UserError, "sparse_mode must be one of accumulate, sample"):
      SparseReward(FakeEnvironment(5), 2, mode="sum")


class SparseRewardBatchTest(parameterized.TestCase):

  @parameterized.parameters("accumulate", "sample")
  def test_the_batched_form_delivers_what_the_wrappers_deliver(self, mode):
    """Each wrapper stepped alone against the batched form fed the same dense rewards; then
    the counters the batch hands back are the ones the wrappers kept."""
    alone = [SparseReward(FakeEnvironment(9, seed), alpha=4, mode=mode) for seed in (0, 1)]
    batched = [SparseReward(FakeEnvironment(9, seed), alpha=4, mode=mode) for seed in (0, 1)]
    for w in alone + batched:
      w.reset()
    batch = SparseRewardBatch(batched, 4, mode)
    for _ in range(6):  # Mid-episode, a window and a half.
      steps = [w.step(np.zeros(1)) for w in alone]
      dense = np.array([w.dense_reward for w in alone])
      got = batch.step(dense, np.array([s.last() for s in steps]))
      np.testing.assert_array_equal(got, [s.reward for s in steps])
    batch.push()  # Only the counters: the batched set's inner environments never stepped.
    counters = lambda w: (w.save()["steps"], w.save()["accumulated"])
    self.assertEqual([counters(w) for w in batched], [counters(w) for w in alone])

  def test_a_batch_is_given_its_sparsity_and_its_environments_share_it(self):
    with self.assertRaisesRegex(ValueError, "share its alpha=2"):
      SparseRewardBatch([SparseReward(FakeEnvironment(3, 0), alpha=2),
                         SparseReward(FakeEnvironment(3, 1), alpha=3)], 2, "accumulate")
    with self.assertRaisesRegex(ValueError, "share its alpha=1 and sparse_mode=accumulate"):
      SparseRewardBatch([SparseReward(FakeEnvironment(3, 0), alpha=2)], 1, "accumulate")


if __name__ == "__main__":
  absltest.main()
