"""config.shaping and config.discriminator are read from their declarations."""

from absl.testing import absltest

from configs.base import get_base_config
from rlff.errors import UserError
from rlff.methods import fields as method_fields
from tests.helpers import tiny_config


class MethodFieldsTest(absltest.TestCase):

  def test_the_base_groups_are_the_declared_defaults(self):
    base = get_base_config()
    for name, field in method_fields.DISCRIMINATOR.items():
      self.assertEqual(base.discriminator[name], field.default, name)
    for name, field in method_fields.SHAPING.items():
      self.assertEqual(base.shaping[name], field.default, name)

  def test_a_cost_per_step_is_allowed_a_negative_weight_is_not(self):
    self.assertEqual(tiny_config(method="ppo-bonus", **{"shaping.bonus": -0.3}).shaping.bonus,
                     -0.3)
    with self.assertRaisesRegex(UserError, r"^shaping.lambda1 must be >= 0, got -0.1$"):
      tiny_config(method="rlff", **{"shaping.lambda1": -0.1})
    with self.assertRaisesRegex(UserError, r"^discriminator.label_smoothing must be in "
                                r"\[0, 0.5\), got 0.5$"):
      tiny_config(method="rlff", **{"discriminator.label_smoothing": 0.5})


if __name__ == "__main__":
  absltest.main()
