"""The batched physics path against dm_control's environments: the same observations, rewards
(sparse and dense), discounts, episode ends and states, bit for bit, along random-action
trajectories that cross an episode's end; exact resume; the one-by-one path where there is no
port."""

import numpy as np
from absl.testing import absltest, parameterized

from rlff.envs import EnvironmentBatch, make_environment
from rlff.envs import batch_of
from rlff.envs.batched.ported import stack_layers
from rlff.envs.suite import SuiteEnvironment
from rlff.envs.batched.suite import SuiteBatch

_FIELDS = ("next_observation", "observation", "reward", "dense_reward", "discount", "last",
           "forward_reward")


def _pair(task, seeds=(3, 4), **kwargs):
  """(one-by-one batch, batched physics batch) of the same environments."""
  make = lambda: [make_environment(task, seed, **kwargs) for seed in seeds]
  sparsity = {k: v for k, v in kwargs.items() if k in ("alpha", "sparse_mode")}
  return EnvironmentBatch(make()), batch_of(make(), **sparsity)


def _actions(rng, n, size):
  return np.clip(rng.uniform(-1.3, 1.3, (n, size)), -1, 1).astype(np.float32)


def _assert_same(test, a, b, where):
  for name in _FIELDS:
    np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=f"{where}: {name}")


class SuiteBatchTest(parameterized.TestCase):

  @parameterized.parameters(
      ("walker-walk", 1010, "accumulate"), ("cheetah-run", 1010, "sample"),
      ("hopper-hop", 1010, "accumulate"), ("humanoid-walk", 1003, "accumulate"),
      ("walker-stand", 40, "accumulate"), ("walker-run", 40, "sample"),
      ("hopper-stand", 40, "accumulate"), ("humanoid-stand", 40, "accumulate"),
      ("humanoid-run", 40, "accumulate"))
  def test_identical_to_dm_control_across_an_episode_end(self, task, steps, mode):
    reference, batch = _pair(task, alpha=7, sparse_mode=mode)
    self.assertIsInstance(batch, SuiteBatch)
    np.testing.assert_array_equal(reference.reset(), batch.reset())
    rng, size = np.random.default_rng(0), reference.action_spec().shape[0]
    ends = 0
    for t in range(steps):
      actions = _actions(rng, len(batch), size)
      a, b = reference.step(actions), batch.step(actions)
      _assert_same(self, a, b, f"{task} step {t}")
      ends += int(b.last.sum())
    self.assertEqual(ends, 2 if steps > 1000 else 0)

  def test_a_state_mujoco_warns_about_raises_physics_error_on_both_paths(self):
    from dm_control.rl import control
    for path in _pair("cheetah-run"):
      path.reset()
      path.step(np.zeros((2, 6), np.float32))
      _, suite = stack_layers(path.envs[1], SuiteEnvironment)
      suite.environment.physics.data.qvel[:] = np.inf  # MuJoCo resets it and counts a warning.
      with self.assertRaises(control.PhysicsError, msg=type(path).__name__):
        path.step(np.zeros((2, 6), np.float32))

  def test_state_matches_the_stacks_and_resumes_exactly(self):
    reference, batch = _pair("walker-walk", alpha=5)
    reference.reset(), batch.reset()
    rng = np.random.default_rng(1)
    for _ in range(23):  # Mid-window, mid-episode.
      actions = _actions(rng, 2, 6)
      reference.step(actions), batch.step(actions)
    state = batch.save()
    expected = reference.save()
    for got, want in zip(state, expected):
      np.testing.assert_array_equal(got["inner"]["inner"]["physics"],
                                    want["inner"]["inner"]["physics"])
      self.assertEqual(got["inner"]["accumulated"], want["inner"]["accumulated"])
      self.assertEqual(got["inner"]["steps"], want["inner"]["steps"])
      self.assertEqual(got["inner"]["inner"]["step_count"], want["inner"]["inner"]["step_count"])
    later = [batch.step(a) for a in [_actions(rng, 2, 6) for _ in range(12)]]
    _, resumed = _pair("walker-walk", seeds=(8, 9), alpha=5)  # Other seeds: the state decides.
    resumed.reset()
    resumed.restore(state)
    rng = np.random.default_rng(1)
    for _ in range(23):
      _actions(rng, 2, 6)
    for t, want in enumerate(later):
      _assert_same(self, want, resumed.step(_actions(rng, 2, 6)), f"resumed step {t}")

  def test_tasks_without_a_port_are_stepped_one_by_one(self):
    batch = batch_of([make_environment("cartpole-balance", seed) for seed in (1, 2)])
    self.assertNotIsInstance(batch, SuiteBatch)
    self.assertIsInstance(batch, EnvironmentBatch)


if __name__ == "__main__":
  absltest.main()
