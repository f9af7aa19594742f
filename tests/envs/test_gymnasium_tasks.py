"""Gymnasium's MuJoCo tasks behind the dm_env stack: termination against truncation, the sparse
flush on either, the time limit, seeding, and a state that restores step for step."""

import numpy as np
from absl.testing import absltest, parameterized

from rlff.envs import check_task, is_gymnasium, make_environment
from rlff.errors import UserError


def play(env, actions):
  """(observation, reward, dense reward, discount, last) per step, resetting after LAST."""
  out = []
  for a in actions:
    timestep = env.step(a)
    out.append((timestep.observation.copy(), timestep.reward, env.dense_reward,
                timestep.discount, timestep.last()))
    if timestep.last():
      env.reset()
  return out


def episode(env, rng, alpha_env=None, dense=None):
  """The TimeSteps of one episode of random actions; each step's dense reward goes to `dense`."""
  env.reset()
  spec = env.action_spec()
  steps = []
  while True:
    timestep = env.step(rng.uniform(spec.minimum, spec.maximum).astype(np.float32))
    steps.append(timestep)
    if dense is not None:
      dense.append(env.dense_reward)
    if timestep.last():
      return steps


class GymnasiumTest(parameterized.TestCase):

  def test_the_forward_term_is_the_reward_less_its_control_cost(self):
    """HalfCheetah-v5's reward is its forward term less 0.1 x the action's squares; the term
    is what tells walking from standing on a task that pays each step alive."""
    env = make_environment("HalfCheetah-v5", 0)
    env.reset()
    self.assertTrue(np.isnan(env.forward_reward))
    action = np.full(6, 0.5, np.float32)
    step = env.step(action)
    self.assertAlmostEqual(env.forward_reward - 0.1 * float(np.sum(np.square(action))),
                           step.reward, places=6)

  def test_names(self):
    self.assertTrue(is_gymnasium("Walker2d-v5"))
    self.assertFalse(is_gymnasium("walker-walk"))
    check_task("Humanoid-v5")
    with self.assertRaisesRegex(UserError, "unknown Gymnasium MuJoCo task 'Walker3d-v5'"):
      check_task("Walker3d-v5")

  def test_a_fall_is_termination_and_the_time_limit_truncation(self):
    rng = np.random.default_rng(0)
    fall = episode(make_environment("Hopper-v5", 0), rng)
    self.assertLess(len(fall), 1000)  # Random actions fall over.
    self.assertEqual(fall[-1].discount, 0.0)
    self.assertTrue(all(t.discount == 1.0 for t in fall[:-1]))
    limit = episode(make_environment("HalfCheetah-v5", 0), rng)  # HalfCheetah never falls.
    self.assertLen(limit, 1000)
    self.assertEqual(limit[-1].discount, 1.0)

  def test_termination_can_be_switched_off(self):
    steps = episode(make_environment("Hopper-v5", 0, terminate_when_unhealthy=False),
                    np.random.default_rng(0))
    self.assertLen(steps, 1000)
    self.assertEqual(steps[-1].discount, 1.0)

  @parameterized.parameters(1, 7, 10)
  def test_the_sparse_reward_flushes_on_termination(self, alpha):
    dense = []
    steps = episode(make_environment("Walker2d-v5", 1, alpha=alpha), np.random.default_rng(1),
                    dense=dense)
    self.assertEqual(steps[-1].discount, 0.0)
    self.assertAlmostEqual(sum(t.reward for t in steps), sum(dense),
                           places=9)
    for k, t in enumerate(steps[:-1], start=1):
      if k % alpha:
        self.assertEqual(t.reward, 0.0)
    self.assertGreater(sum(dense), 0.0)  # The healthy bonus.

  def test_seeds_and_reseed(self):
    a, b = make_environment("Hopper-v5", 5), make_environment("Hopper-v5", 5)
    np.testing.assert_array_equal(a.reset().observation, b.reset().observation)
    other = make_environment("Hopper-v5", 6).reset().observation
    self.assertFalse(np.array_equal(a.reset().observation, other))
    a.reseed(5)
    np.testing.assert_array_equal(a.reset().observation,
                                  make_environment("Hopper-v5", 5).reset().observation)

  @parameterized.parameters("Hopper-v5", "Walker2d-v5", "HalfCheetah-v5")
  def test_state_round_trip_step_for_step(self, task):
    rng = np.random.default_rng(3)
    env = make_environment(task, 11, alpha=10)
    env.reset()
    for a in rng.uniform(-1, 1, (15, env.action_spec().shape[0])):
      env.step(a.astype(np.float32))
    state = env.save()
    actions = rng.uniform(-1, 1, (300, env.action_spec().shape[0])).astype(np.float32)
    first = play(env, actions)  # Crosses episode ends: the env's RNG is restored too.
    other = make_environment(task, 99, alpha=10)
    other.reset()
    other.restore(state)
    second = play(other, actions)
    if task != "HalfCheetah-v5":
      self.assertTrue(any(step[4] for step in first), "expected an episode end in 300 steps")
    for (o1, *rest1), (o2, *rest2) in zip(first, second):
      np.testing.assert_array_equal(o1, o2)
      self.assertEqual(rest1, rest2)

  def test_state_of_a_fresh_environment(self):
    env = make_environment("Hopper-v5", 4)
    state = env.save()  # Before any reset: the next reset must still be the seeded one.
    other = make_environment("Hopper-v5", 8)
    other.restore(state)
    np.testing.assert_array_equal(other.reset().observation,
                                  make_environment("Hopper-v5", 4).reset().observation)


if __name__ == "__main__":
  absltest.main()
