"""Suite loading, observation flattening, and exact environment state capture."""

import numpy as np
from absl.testing import absltest

from rlff.envs import FlattenObservation, make_environment, parse_task
from rlff.envs.flatten import observation_layout
from rlff.envs.suite import load_dm_control
from rlff.errors import UserError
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
    state = env.get_state()
    actions = rng.uniform(-1, 1, (900, 6))

    def play(e):
      out = []
      for a in actions:
        timestep = e.step(a)
        if timestep.last():
          timestep = e.reset()  # Crosses an episode boundary: the task RNG is restored too.
        out.append((timestep.observation.copy(), timestep.reward, e.last_dense_reward))
      return out

    first = play(env)
    other = make_environment("walker-walk", seed=99, alpha=10)
    other.reset()
    other.set_state(state)
    second = play(other)
    for (o1, r1, d1), (o2, r2, d2) in zip(first, second):
      np.testing.assert_array_equal(o1, o2)
      self.assertEqual(r1, r2)
      self.assertEqual(d1, d2)


class NamedIndexTest(absltest.TestCase):

  def test_memoized_indexing_matches_dm_control(self):
    for task in ("cheetah-run", "hopper-hop", "humanoid-walk", "walker-walk", "finger-spin"):
      plain = load_dm_control(task, seed=5)
      ours = make_environment(task, seed=5)
      spec = plain.action_spec()
      rng = np.random.default_rng(1)
      expected, got = plain.reset(), ours.reset()
      for t in range(300):
        np.testing.assert_array_equal(got.observation, np.concatenate(
            [np.ravel(v) for v in expected.observation.values()]).astype(np.float32), task)
        self.assertEqual(got.reward, expected.reward, f"{task} step {t}")
        action = rng.uniform(spec.minimum, spec.maximum)
        expected, got = plain.step(action), ours.step(action)

  def test_named_reads_and_writes_reach_the_arrays(self):
    env = make_environment("walker-walk", seed=0)
    physics = env.physics
    physics.named.data.qpos["rooty"] = 0.25
    self.assertEqual(physics.data.qpos[physics.model.name2id("rooty", "joint")], 0.25)
    self.assertEqual(physics.named.data.qpos["rooty"], 0.25)
    self.assertEqual(physics.named.data.qpos[["rooty"]].tolist(), [0.25])  # Unhashable key.
    self.assertEqual(physics.named.data.xpos["torso", "z"], physics.named.data.xpos["torso"][2])
    with self.assertRaises(KeyError):
      physics.named.data.qpos["no-such-joint"]

  def test_keys_with_lists_slices_and_numbers_read_as_dm_control_reads_them(self):
    ours = make_environment("walker-walk", seed=0).physics
    plain = load_dm_control("walker-walk", seed=0).physics
    for physics in (ours, plain):
      physics.data.qpos[:] = np.linspace(-1, 1, physics.data.qpos.size)
      physics.forward()
    keys = [(slice(1, None), ["xx", "xz"]), ["rooty", "rootz"], (slice(1, 3), "x"), 1, True,
            np.int64(2), (1, "z"), slice(None, 2), np.array([1, 2])]
    for field in ("qpos", "xpos", "xmat"):
      for key in keys * 2:  # The second pass reads from the memo.
        try:
          expected = getattr(plain.named.data, field)[key]
        except (KeyError, IndexError, ValueError) as e:
          with self.assertRaises(type(e), msg=f"{field}[{key!r}]"):
            getattr(ours.named.data, field)[key]
          continue
        got = getattr(ours.named.data, field)[key]
        self.assertEqual(np.shape(got), np.shape(expected), f"{field}[{key!r}]")
        np.testing.assert_array_equal(got, expected, f"{field}[{key!r}]")
    with self.assertRaises(IndexError):  # A float is no index, even after 1 was memoized.
      ours.named.data.qpos[1.0]


if __name__ == "__main__":
  absltest.main()
