"""The run's groups are read from their declarations, and every group is gathered in GROUPS."""

from absl.testing import absltest

from configs.base import get_base_config
from rlff import runtime
from rlff.training import fields as training_fields
from rlff.training import layout


class TrainingFieldsTest(absltest.TestCase):

  def test_the_choices_are_the_runtimes_and_layouts(self):
    self.assertEqual(training_fields.KINDS, runtime.KINDS)
    self.assertEqual(training_fields.LAYOUTS, layout.LAYOUTS)

  def test_every_group_of_the_base_config_is_declared(self):
    base = get_base_config()
    groups = {k for k, v in base.items() if hasattr(v, "items")}
    self.assertEqual(groups, set(training_fields.GROUPS))
    for group, declared in training_fields.GROUPS.items():
      self.assertEqual(sorted(base[group].keys()), sorted(declared), group)

  def test_a_changed_behaviour_reads_as_the_old_one(self):
    self.assertEqual(training_fields.RUNTIME["layout"].value_before, "fixed")
    self.assertIs(training_fields.RUNTIME["compiled_update"].value_before, False)


if __name__ == "__main__":
  absltest.main()
