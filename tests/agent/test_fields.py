"""config.ppo and config.network are read from their declarations."""

from absl.testing import absltest

from configs.base import get_base_config
from rlff.agent import fields as agent_fields
from rlff.agent.networks import ACTIVATIONS
from rlff.errors import UserError
from tests.helpers import tiny_config


class AgentFieldsTest(absltest.TestCase):

  def test_the_base_groups_are_the_declared_defaults(self):
    base = get_base_config()
    for group, declared in (("ppo", agent_fields.PPO), ("network", agent_fields.NETWORK)):
      for name, field in declared.items():
        self.assertEqual(base[group][name], field.default, f"{group}.{name}")

  def test_the_activations_are_the_networks(self):
    self.assertEqual(agent_fields.ACTIVATIONS, tuple(ACTIVATIONS))

  def test_an_unset_field_takes_its_type_from_the_shell_and_stays_checked(self):
    self.assertIsNone(get_base_config().ppo.entropy_coef)
    self.assertEqual(tiny_config(**{"ppo.entropy_coef": 0.02}).ppo.entropy_coef, 0.02)
    with self.assertRaisesRegex(UserError, r"^ppo.entropy_coef must be >= 0 \(or unset"):
      tiny_config(**{"ppo.entropy_coef": -0.5})


if __name__ == "__main__":
  absltest.main()
