"""The one declaration of every method: add a method here, write its reward function in
rlff/methods/rewards.py, test it, and nothing else changes.

Config validation, `resolve`, sweeps (methods and variants), the metrics file's columns and
the figures' labels all read this table. Each entry says:

  reward      its r' (rlff.methods.rewards), called with exactly the inputs and
              `config.shaping` fields its signature names
  reference   what its discriminator is trained against: "failures", "demos", or None
  env_reward  the environment reward it is defined on: "sparse" (alpha) or "dense"
  defaults    config fields it sets when the config leaves them unset (None)
  metrics     the reward/* terms its reward function logs
"""

import dataclasses
import inspect
from typing import Callable

from rlff.methods import rewards

# What the learner gives every reward function (rlff.agent.learner.RewardInputs, plus log D).
INPUTS = ("env_reward", "log_d", "value", "next_value", "discount", "last", "gamma",
          "gae_lambda")
INPUTS_NEEDING_D = ("log_d",)
REFERENCES = ("failures", "demos")
ENV_REWARDS = ("sparse", "dense")

# config.shaping: every method parameter, with its default and what it does.
SHAPING = {
    "lambda1": (0.1, "Weight of log D in rlff and pofd (the paper's lambda_1)."),
    "use_discriminator": (True, "rlff: keep the lambda1 log D term (off = ablation)."),
    "use_advantage": (True, "rlff: keep the sigmoid(A) term (off = ablation)."),
    "env_reward_coef": (0.0, "gail: weight of the dense env reward (0 = pure imitation)."),
}


@dataclasses.dataclass(frozen=True)
class Method:
  name: str
  reward: Callable
  reference: str | None = None
  env_reward: str = "sparse"
  defaults: dict = dataclasses.field(default_factory=dict)
  metrics: tuple[str, ...] = ()
  description: str = ""

  def __post_init__(self):
    if self.reference not in (None, *REFERENCES):
      raise ValueError(f"{self.name}: reference must be None or one of {REFERENCES}")
    if self.env_reward not in ENV_REWARDS:
      raise ValueError(f"{self.name}: env_reward must be one of {ENV_REWARDS}")
    unknown = [p for p in self.inputs + self.parameters if p not in INPUTS and p not in SHAPING]
    if unknown:
      raise ValueError(f"{self.name}: {self.reward.__name__} takes {unknown}, which are neither "
                       f"learner inputs {INPUTS} nor config.shaping fields {tuple(SHAPING)}")
    if (self.reference is None) == any(p in INPUTS_NEEDING_D for p in self.inputs):
      raise ValueError(f"{self.name}: a reward that reads log D needs reference data, and "
                       "reference data is only for rewards that read log D")

  @property
  def inputs(self) -> tuple[str, ...]:
    """The learner inputs the reward reads (its positional parameters)."""
    return tuple(name for name, p in inspect.signature(self.reward).parameters.items()
                 if p.kind is not p.KEYWORD_ONLY)

  @property
  def parameters(self) -> tuple[str, ...]:
    """The config.shaping fields the reward reads (its keyword-only parameters)."""
    return tuple(name for name, p in inspect.signature(self.reward).parameters.items()
                 if p.kind is p.KEYWORD_ONLY)


def _table(*methods: Method) -> dict[str, Method]:
  return {m.name: m for m in methods}


METHODS = _table(
    # The paper's objective (Eq. 3, 5) keeps -H(pi) against the discriminator term, which
    # otherwise rewards a policy for looking unlike random actions, i.e. for shrinking its std.
    Method("rlff", rewards.rlff_reward, reference="failures",
           defaults={"ppo.entropy_coef": 0.01},
           metrics=("reward/disc_bonus", "reward/advantage_bonus"),
           description="The paper's: away from failed experiences, Eq. 4."),
    Method("ppo", rewards.ppo_reward, description="PPO on the environment reward."),
    Method("pofd", rewards.pofd_reward, reference="demos", metrics=("reward/disc_bonus",),
           description="Kang et al. 2018: toward expert demonstrations."),
    Method("gail", rewards.gail_reward, reference="demos", env_reward="dense",
           metrics=("reward/disc_bonus",), description="Ho & Ermon 2016: imitation."),
)

# Named variants: a method with settings of its own, usable wherever a method name is (sweeps).
VARIANTS = {"ppo-dense": {"method": "ppo", "alpha": 1}}
# Defaults every method gets unless its entry sets its own.
COMMON_DEFAULTS = {"ppo.entropy_coef": 0.0}


def get(name: str) -> Method:
  return METHODS[name]


def defaults(name: str) -> dict:
  return {**COMMON_DEFAULTS, **METHODS[name].defaults}


def metric_names() -> tuple[str, ...]:
  """Every reward/* column any method logs, in registry order (the metrics file keeps them all,
  so runs of different methods share one column list)."""
  return tuple(dict.fromkeys(m for method in METHODS.values() for m in method.metrics))


def uses_dense_reward(name: str) -> bool:
  """Whether the method trains on the dense reward whatever alpha says (figures label it so)."""
  return METHODS[name].env_reward == "dense"
