"""make_relabeller: each method gets a discriminator only with reference data, and an auxiliary
critic only with an aux_reward, shaped and fitted as the config says."""

import torch
from absl.testing import absltest

from rlff.methods import registry
from rlff.methods.relabeller import make_relabeller
from tests.helpers import tiny_config

OBS, ACT = 5, 1


class MakeRelabellerTest(absltest.TestCase):

  def make(self, name, **fields):
    config = tiny_config(method=name, **fields)
    reference = (torch.zeros(4, OBS), torch.zeros(4, ACT))
    with_data = registry.get(name).reference is not None
    return make_relabeller(name, config.shaping.to_dict(), config.discriminator, OBS, ACT,
                           seed=0, reference=reference if with_data else None,
                           network_config=config.network, ppo_config=config.ppo)

  def test_each_method_gets_only_its_parts(self):
    for name in registry.METHODS:
      method = registry.get(name)
      relabeller = self.make(name)
      self.assertEqual(relabeller.method.name, name)
      self.assertEqual(relabeller.discriminator is not None, method.reference is not None, name)
      self.assertEqual(relabeller.aux_critic is not None, method.aux_reward is not None, name)

  def test_the_auxiliary_critic_is_shaped_like_the_agents_critic(self):
    relabeller = self.make("rlff", **{"network.value_hidden": (7, 3), "ppo.epochs": 3})
    widths = [m.out_features for m in relabeller.aux_critic.net.modules()
              if isinstance(m, torch.nn.Linear)]
    self.assertEqual(widths, [7, 3, 1])
    self.assertEqual(relabeller.aux_critic.epochs, 3)


if __name__ == "__main__":
  absltest.main()
