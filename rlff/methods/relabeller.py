"""What the learner is handed for a run: the method's ShapedReward with its discriminator, its
auxiliary critic and its source of failures, built from the config's sections."""

from rlff.methods import registry
from rlff.methods.aux_critic import AuxCritic
from rlff.methods.discriminator import Discriminator, DiscriminatorTrainer
from rlff.methods.own_failures import OwnFailures
from rlff.methods.relative_failures import RelativeFailures
from rlff.methods.shaped import ShapedReward


def make_relabeller(name: str, shaping: dict, discriminator_config, obs_dim: int, act_dim: int,
                    seed: int, reference=None, network_config=None, ppo_config=None,
                    own_failures: OwnFailures | None = None,
                    relative: RelativeFailures | None = None) -> ShapedReward:
  """The learner's RewardRelabeller for method `name`; `reference` = (observations, actions)
  tensors for methods with reference data, which `own_failures` replaces as the run goes;
  with `relative` (failures relative to the run) there is no reference set. An
  auxiliary critic is shaped like the agent's (network_config.value_hidden) and fitted with
  ppo_config's learning rate, epochs, minibatches and gradient-norm limit (PPO's clip_eps is
  not its: its loss is plain squared error), on normalized targets with the centred advantage
  term."""
  method = registry.get(name)
  trainer = aux = None
  if method.reference is not None:
    d = discriminator_config
    trainer = DiscriminatorTrainer(
        Discriminator(obs_dim, act_dim, tuple(d.hidden), d.activation, d.state_only), d,
        seed=seed)
  if method.aux_reward is not None:
    n, p = network_config, ppo_config
    aux = AuxCritic(obs_dim, tuple(n.value_hidden), n.activation, p.learning_rate, p.epochs,
                    p.num_minibatches, p.max_grad_norm, seed=seed,
                    normalize_targets=shaping.get("advantage_form") == "centred")
  return ShapedReward(method, shaping, trainer, reference, aux, own_failures, relative)
