"""Methods: each one's reward r', the discriminator, and the registry that declares them.

`make_relabeller` builds what the learner is handed for a run; `registry.METHODS` is the one
place a method is declared.
"""

from rlff.methods import registry
from rlff.methods.discriminator import Discriminator, DiscriminatorTrainer
from rlff.methods.registry import METHODS, VARIANTS, Method
from rlff.methods.shaped import ShapedReward


def make_relabeller(name: str, shaping: dict, discriminator_config, obs_dim: int, act_dim: int,
                    seed: int, reference=None) -> ShapedReward:
  """The learner's RewardRelabeller for method `name`; `reference` = (observations, actions)
  tensors for methods with reference data."""
  method = registry.get(name)
  trainer = None
  if method.reference is not None:
    d = discriminator_config
    trainer = DiscriminatorTrainer(
        Discriminator(obs_dim, act_dim, tuple(d.hidden), d.activation), d, seed=seed)
  return ShapedReward(method, shaping, trainer, reference)


__all__ = ["METHODS", "VARIANTS", "Discriminator", "DiscriminatorTrainer", "Method",
           "ShapedReward", "make_relabeller", "registry"]
