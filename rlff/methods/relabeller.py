"""What the learner is handed for a run: the method's ShapedReward with its discriminator, its
auxiliary critic, its source of reference data and its part, built from the config's sections."""

from rlff.agent import adam_step
from rlff.methods import registry
from rlff.methods.aux_critic import AuxCritic
from rlff.methods.discriminator import Discriminator, DiscriminatorTrainer
from rlff.failures.own_episodes import OwnFailures
from rlff.failures.relative import RelativeFailures
from rlff.methods.shaped import ShapedReward
from rlff.methods.top_episodes import TopEpisodes


def make_relabeller(name: str, shaping: dict, discriminator_config, obs_dim: int, act_dim: int,
                    seed: int, reference=None, network_config=None, ppo_config=None,
                    own_failures: OwnFailures | None = None,
                    relative: RelativeFailures | None = None,
                    loss_step=adam_step.eager) -> ShapedReward:
  """The learner's RewardRelabeller for method `name`; `reference` = (observations, actions)
  tensors for methods with reference data, which `own_failures` replaces as the run goes;
  with `relative` (failures relative to the run) there is no reference set. An
  auxiliary critic is shaped like the agent's (network_config.value_hidden) and fitted with
  ppo_config's learning rate, epochs, minibatches and gradient-norm limit (PPO's clip_eps is
  not its: its loss is plain squared error), on normalized targets with the centred advantage
  term. Every network the method trains steps with `loss_step` (rlff.agent.adam_step: eager,
  or compiled where the build compiles PPO's step)."""
  method = registry.get(name)
  trainer = aux = part = None
  source = own_failures
  num_envs = ppo_config.num_envs if ppo_config is not None else 1
  if method.reference == "best":  # The run's own top K episodes, filled as they finish.
    source = TopEpisodes(num_envs, shaping["imitation_top_k"])
  if method.part is not None:
    part = method.part.build(obs_dim, act_dim, num_envs,
                             {field: shaping[field] for field in method.fields}, seed,
                             loss_step)
  if method.reference is not None:
    d = discriminator_config
    trainer = DiscriminatorTrainer(
        Discriminator(obs_dim, act_dim, tuple(d.hidden), d.activation, d.state_only), d,
        seed=seed, loss_step=loss_step)
  if method.aux_reward is not None:
    n, p = network_config, ppo_config
    aux = AuxCritic(obs_dim, tuple(n.value_hidden), n.activation, p.learning_rate, p.epochs,
                    p.num_minibatches, p.max_grad_norm, seed=seed,
                    normalize_targets=shaping.get("advantage_form") == "centred",
                    loss_step=loss_step)
  return ShapedReward(method, shaping, trainer, reference, aux, source, relative, part)
