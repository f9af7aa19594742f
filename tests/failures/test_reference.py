"""A run's reference data from its config: derived failures, shipped sets, config errors."""

import pathlib

import numpy as np
from absl.testing import absltest

from rlff.data import demos
from rlff.failures import generators, reference
from rlff.envs import make_environment
from rlff.errors import UserError
from tests.helpers import small_set, tiny_config

ROOT = pathlib.Path(__file__).resolve().parents[2]
TASK = "cartpole-balance"


class ReferenceTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    self.dir = pathlib.Path(self.create_tempdir().full_path)
    self.expert = demos.save(self.dir / "expert.npz", small_set(episodes=2, seed=4))

  def config(self, **overrides):
    return tiny_config(**{"demos.path": str(self.expert), **overrides})

  def test_derived_failures_are_seeded(self):
    a = reference.failed_experiences(self.config(**{"failures.seed": 1}))
    b = reference.failed_experiences(self.config(**{"failures.seed": 1}))
    c = reference.failed_experiences(self.config(**{"failures.seed": 2}))
    np.testing.assert_array_equal(a.actions, b.actions)
    self.assertFalse(np.array_equal(a.actions, c.actions))
    self.assertEqual(a.metadata["source"]["kind"], "random_actions")
    np.testing.assert_array_equal(a.observations, demos.load(self.expert).observations)

  def test_random_policy_generator_and_margin(self):
    config = self.config(**{"failures.generator": "random_policy", "failures.margin": 10.0})
    data = reference.failed_experiences(config)
    self.assertEqual(data.metadata["source"]["kind"], "random_policy")
    self.assertEqual(data.metadata["source"]["total"], 2)

  def test_failure_file_for_another_task_fails_before_training(self):
    other = demos.save(self.dir / "other.npz", generators.random_policy("cartpole-swingup", 1, 0))
    with self.assertRaisesRegex(UserError,
                                "recorded on task cartpole-swingup, not cartpole-balance"):
      reference.failed_experiences(self.config(**{"failures.path": str(other)}))

  def test_every_shipped_set_fits_its_task(self):
    shipped = sorted(demos.SHIPPED.glob("*.npz"))
    self.assertContainsSubset({"walker-walk", "cheetah-run", "hopper-hop", "humanoid-walk",
                               "HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Humanoid-v5"},
                              {p.stem for p in shipped})
    for path in shipped:
      data = demos.load_shipped(path.stem, make_environment(path.stem, 0))
      self.assertEqual(data.task, path.stem)
      self.assertGreaterEqual(data.num_episodes, 3, path.stem)

  def test_no_shipped_set(self):
    with self.assertRaisesRegex(UserError, "no expert demonstrations ship for cartpole-balance"):
      reference.expert_demonstrations(tiny_config())

  def test_bad_generator_is_a_config_error(self):
    with self.assertRaisesRegex(UserError, "failures.generator must be one of random_actions"):
      tiny_config(**{"failures.generator": "noisy_expert"})


if __name__ == "__main__":
  absltest.main()
