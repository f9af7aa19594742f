"""An older run's stored config reads as today's fields would have run it."""

from absl.testing import absltest

from configs.base import get_base_config
from rlff.methods import registry
from rlff.training import stored


class StoredTest(absltest.TestCase):

  def test_every_added_field_is_a_field_of_the_base_config(self):
    flat = registry.flatten(get_base_config().to_dict())
    self.assertEqual([k for k in stored.added_fields() if k not in flat], [])

  def test_a_missing_field_reads_as_its_before_and_a_removed_one_goes(self):
    old = stored.with_added_fields({"runtime": {"learner_processes": 2},
                                    "ppo": {"backend": "torch"}, "failures": {"window": 32}})
    self.assertEqual(old["runtime"]["layout"], "fixed")
    self.assertNotIn("learner_processes", old["runtime"])
    self.assertNotIn("backend", old["ppo"])
    self.assertEqual(old["failures"]["window"], 32)
    self.assertEqual(old["failures"]["worst_share"], 0.2)
    self.assertEqual(old["shaping"]["lambda1"], 0.1)

  def test_a_removed_field_with_another_value_stays_as_a_difference(self):
    self.assertEqual(stored.with_added_fields({"ppo": {"backend": "numpy"}})["ppo"]["backend"],
                     "numpy")


if __name__ == "__main__":
  absltest.main()
