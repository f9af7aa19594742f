"""Suite loading by name, time limits as truncation, reseeding, and exact state capture."""

from unittest import mock

import numpy as np
from absl.testing import absltest

from rlff.envs import make_environment, parse_task
from rlff.envs.suite import load_dm_control
from rlff.errors import UserError


class SuiteTest(absltest.TestCase):

  def test_parse_task(self):
    self.assertEqual(parse_task("humanoid-walk"), ("humanoid", "walk"))
    with self.assertRaisesRegex(UserError, "unknown task 'walker-fly'.*walker-walk"):
      parse_task("walker-fly")

  def test_paper_tasks_load(self):
    for task, (obs, act) in {"cheetah-run": (17, 6), "hopper-hop": (15, 4),
                             "humanoid-walk": (67, 21), "walker-walk": (24, 6)}.items():
      env = make_environment(task, seed=0)
      self.assertEqual(env.observation_spec().shape, (obs,), task)
      self.assertEqual(env.action_spec().shape, (act,), task)

  def test_time_limit_is_truncation(self):
    env = make_environment("cartpole-balance", seed=0, alpha=10)
    env.reset()
    for _ in range(999):
      self.assertFalse(env.step(np.zeros(1)).last())
    timestep = env.step(np.zeros(1))
    self.assertTrue(timestep.last())
    self.assertEqual(timestep.discount, 1.0)

  def test_a_task_is_compiled_once_and_each_environment_has_its_own_model(self):
    from dm_control.mujoco import wrapper
    load_dm_control("walker-run", 0)  # Compiled here, or by an earlier test.
    with mock.patch.object(wrapper.MjModel, "from_xml_string",
                           wraps=wrapper.MjModel.from_xml_string) as compile_:
      a, b = load_dm_control("walker-run", 1), load_dm_control("walker-run", 2)
    compile_.assert_not_called()
    a.physics.model.opt.timestep *= 2  # A task may change its model; the other's stays.
    self.assertEqual(b.physics.model.opt.timestep * 2, a.physics.model.opt.timestep)
    self.assertNotEqual(a.physics.model.ptr, b.physics.model.ptr)
    for env in (a, b):
      env.reset()
      env.step(np.zeros(env.action_spec().shape))

  def test_reseed_matches_a_fresh_environment(self):
    fresh = make_environment("walker-walk", seed=42)
    reused = make_environment("walker-walk", seed=1)
    reused.reset()
    reused.step(np.ones(6))
    reused.reseed(42)
    np.testing.assert_array_equal(fresh.reset().observation, reused.reset().observation)

  def test_state_round_trip_mid_episode_is_exact(self):
    env = make_environment("walker-walk", seed=3, alpha=10)
    rng = np.random.default_rng(0)
    env.reset()
    for _ in range(137):
      env.step(rng.uniform(-1, 1, 6))
    state = env.save()
    actions = rng.uniform(-1, 1, (900, 6))

    def play(e):
      out = []
      for a in actions:
        timestep = e.step(a)
        if timestep.last():
          timestep = e.reset()  # Crosses an episode boundary: the task RNG is restored too.
        out.append((timestep.observation.copy(), timestep.reward, e.dense_reward))
      return out

    first = play(env)
    other = make_environment("walker-walk", seed=99, alpha=10)
    other.reset()
    other.restore(state)
    second = play(other)
    for (o1, r1, d1), (o2, r2, d2) in zip(first, second):
      np.testing.assert_array_equal(o1, o2)
      self.assertEqual(r1, r2)
      self.assertEqual(d1, d2)


if __name__ == "__main__":
  absltest.main()
