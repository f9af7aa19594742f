"""config.failures declared once: a knob added in one place (rlff/failures/fields.py) is
defaulted, validated, recorded, read as its `before` by an older run, and handed by name to the
source that reads it, with nothing else edited."""

from unittest import mock

from absl.testing import absltest

from configs.base import get_base_config
from rlff.errors import UserError
from rlff.failures import fields as failure_fields
from rlff.failures.fields import Field
from rlff.training import build, stored
from rlff.training.config import resolve
from tests.helpers import tiny_config

NEW = {"min_gap": Field(0.0, "A made-up knob of relative failures.", low=0, before=1.0)}


class FailureFieldsTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    for declared in (failure_fields.RELATIVE, failure_fields.FAILURES):
      patch = mock.patch.dict(declared, NEW)
      patch.start()
      self.addCleanup(patch.stop)

  def relative_config(self, **overrides):
    return tiny_config(method="rlff", **{"failures.relative": True, **overrides})

  def test_a_new_knob_is_defaulted_validated_recorded_and_read(self):
    self.assertEqual(get_base_config().failures.min_gap, 0.0)                  # defaulted
    with self.assertRaisesRegex(UserError, r"^failures.min_gap must be >= 0, got -1.0$"):
      self.relative_config(**{"failures.min_gap": -1.0})                        # validated
    config = resolve(self.relative_config(**{"failures.min_gap": 2.0}))
    self.assertEqual(config.to_dict()["failures"]["min_gap"], 2.0)              # recorded
    self.assertEqual(stored.with_added_fields({"failures": {}})["failures"]["min_gap"], 1.0)
    with mock.patch.object(build, "RelativeFailures") as source:
      build.relative_failures(config, 3, 1)                                     # read
    self.assertEqual(source.call_args.kwargs["min_gap"], 2.0)
    self.assertEqual(source.call_args.kwargs["worst_share"], config.failures.worst_share)

  def test_the_declared_constants_are_the_sources_own(self):
    from rlff.failures import reference, relative
    self.assertEqual(relative.LABELS, failure_fields.LABELS)
    self.assertIn(get_base_config().failures.generator, failure_fields.GENERATORS)
    self.assertTrue(callable(reference.failed_experiences))


if __name__ == "__main__":
  absltest.main()
