"""What a method is, as the registry declares it: its reward r' (a function whose signature is
its interface), the reference data its discriminator is trained against, the environment
reward it is defined on, its defaults, metrics and own config fields, and the part it keeps
across iterations (a replay, a heap, a reward model), which may add a loss to PPO's.

The table of methods is rlff/methods/registry.py; docs/extending.md is the recipe.
"""

import dataclasses
import inspect
from collections.abc import Callable

from rlff.fields import Field
from rlff.methods.fields import SHAPING

# What the learner gives every reward function (rlff.agent.learner.RewardInputs, plus log D).
# What a method's part provides (Part.provides): the guidance of ircr, the learned reward of rrd.
INPUTS = ("env_reward", "log_d", "log_d_next", "logit_d", "value", "next_value", "aux_value",
          "aux_next_value", "discount", "last", "gamma", "gae_lambda", "env_reward_scale",
          "guidance_reward", "model_reward")
INPUTS_NEEDING_AUX = ("aux_value", "aux_next_value")
INPUTS_NEEDING_D = ("log_d", "log_d_next", "logit_d")
INPUTS_FROM_PARTS = ("guidance_reward", "model_reward")
# failures, demos: sets loaded or derived (rlff/failures/); best: the run's own best episodes
# (rlff/methods/top_episodes.py).
REFERENCES = ("failures", "demos", "best")
ENV_REWARDS = ("sparse", "dense")


@dataclasses.dataclass(frozen=True)
class Part:
  """What a method keeps across iterations beyond a discriminator and an auxiliary critic (a
  replay, a heap, a reward model), named by module and class so that reading the registry
  imports no torch. The class is built as cls(obs_dim, act_dim, num_envs, fields, seed,
  loss_step), with the method's own `fields` by name and the build's `loss_step` for whatever
  it trains (rlff.agent.adam_step), and has:

    provide(inputs) -> {input: [T, B] array}   the reward inputs it gives (`provides`), before
                                               the reward is computed
    observe(inputs) -> metrics                 after: it takes the rollout's finished episodes
                                               and fits on them
    after_update(agent, optimizer, max_grad_norm) -> metrics
                                               with `adds_loss`: its own loss on the agent,
                                               stepped after PPO's epochs
    save() -> dict, restore(dict)              all of its state, for an exact resume
  """
  module: str
  name: str
  provides: tuple[str, ...] = ()
  adds_loss: bool = False

  def build(self, obs_dim: int, act_dim: int, num_envs: int, fields: dict, seed: int,
            loss_step):
    import importlib
    return getattr(importlib.import_module(self.module), self.name)(obs_dim, act_dim, num_envs,
                                                                    fields, seed, loss_step)


@dataclasses.dataclass(frozen=True)
class Method:
  name: str
  reward: Callable
  reference: str | None = None
  env_reward: str = "sparse"
  defaults: dict = dataclasses.field(default_factory=dict)
  metrics: tuple[str, ...] = ()
  description: str = ""
  aux_reward: Callable | None = None
  equation: str = ""  # r' as the README's methods table prints it.
  # config.shaping fields only this method reads: name -> rlff.fields.Field. A field's default
  # must leave every other method as it was: a stored config that predates it reads as that.
  fields: dict[str, Field] = dataclasses.field(default_factory=dict)
  # Its state beyond D and V_aux; with `part.adds_loss` it adds a loss to PPO's, not a reward.
  part: Part | None = None
  # A boolean config.shaping field without which the reward reads no aux_value (rlff's
  # use_advantage): with it off, V_aux is neither evaluated nor fitted, work that feeds nothing.
  aux_gate: str | None = None

  def __post_init__(self):
    if self.reference not in (None, *REFERENCES):
      raise ValueError(f"{self.name}: reference must be None or one of {REFERENCES}")
    if self.env_reward not in ENV_REWARDS:
      raise ValueError(f"{self.name}: env_reward must be one of {ENV_REWARDS}")
    not_fields = [name for name, spec in self.fields.items() if not isinstance(spec, Field)]
    if not_fields:
      raise ValueError(f"{self.name}: fields {not_fields} must be rlff.fields.Field entries")
    aux = inputs_of(self.aux_reward) if self.aux_reward else ()
    unknown = [p for p in self.inputs + aux + self.parameters
               if p not in INPUTS and p not in SHAPING and p not in self.fields]
    if unknown:
      raise ValueError(f"{self.name}: {self.reward.__name__} takes {unknown}, which are neither "
                       f"learner inputs {INPUTS} nor config.shaping fields {tuple(SHAPING)}")
    if (self.reference is None) == any(p in INPUTS_NEEDING_D for p in self.inputs):
      raise ValueError(f"{self.name}: a reward that reads log D needs reference data, and "
                       "reference data is only for rewards that read log D")
    if (self.aux_reward is None) == any(p in INPUTS_NEEDING_AUX for p in self.inputs):
      raise ValueError(f"{self.name}: a reward that reads aux_value needs an aux_reward for its "
                       "critic to learn, and only such a reward has one")
    if self.aux_gate is not None and self.aux_gate not in self.parameters:
      raise ValueError(f"{self.name}: aux_gate {self.aux_gate!r} is not a field its reward reads")
    provided = self.part.provides if self.part else ()
    missing = [p for p in self.inputs if p in INPUTS_FROM_PARTS and p not in provided]
    if missing:
      raise ValueError(f"{self.name}: its reward reads {missing}, which only a part that "
                       "provides them gives")

  @property
  def adds_loss(self) -> bool:
    """Whether it adds a loss to PPO's (the declaration says which: a loss, or a reward)."""
    return bool(self.part and self.part.adds_loss)

  @property
  def inputs(self) -> tuple[str, ...]:
    """The learner inputs the reward reads (its positional parameters)."""
    return inputs_of(self.reward)

  @property
  def parameters(self) -> tuple[str, ...]:
    """The config.shaping fields the reward (and its aux reward) read: keyword-only parameters."""
    both = parameters_of(self.reward) + (parameters_of(self.aux_reward) if self.aux_reward else ())
    return tuple(dict.fromkeys(both))


def inputs_of(function: Callable) -> tuple[str, ...]:
  return tuple(name for name, p in inspect.signature(function).parameters.items()
               if p.kind is not p.KEYWORD_ONLY)


def parameters_of(function: Callable) -> tuple[str, ...]:
  return tuple(name for name, p in inspect.signature(function).parameters.items()
               if p.kind is p.KEYWORD_ONLY)
