"""The one declaration of every method: add a method here (or `register` it), write its reward
function in rlff/methods/rewards.py, test it, and nothing else is edited (docs/extending.md).

Config validation, `resolve`, sweeps (methods and variants), the metrics file's columns and
the figures' labels all read this table. Each entry says:

  reward      its r' (rlff.methods.rewards), called with exactly the inputs and
              `config.shaping` fields its signature names
  reference   what its discriminator is trained against: "failures", "demos", or None
  env_reward  the environment reward it is defined on: "sparse" (alpha) or "dense"
  defaults    config fields it sets when the config leaves them unset (None)
  metrics     the reward/* terms its reward function logs
  aux_reward  a reward (without the method's own advantage term) whose returns an auxiliary
              critic V_aux is trained on; the reward function then reads `aux_value`

The config.shaping fields are declared once, in SHAPING (below, or by `register`): the base
config's `shaping` group, its validation and the value a stored config that predates a field
reads as (rlff.experiments.config.added_fields) all come from there.
"""

import dataclasses
import inspect
from collections.abc import Callable

from rlff.methods import rewards

# What the learner gives every reward function (rlff.agent.learner.RewardInputs, plus log D).
INPUTS = ("env_reward", "log_d", "log_d_next", "logit_d", "value", "next_value", "aux_value",
          "aux_next_value", "discount", "last", "gamma", "gae_lambda", "env_reward_scale")
INPUTS_NEEDING_AUX = ("aux_value", "aux_next_value")
INPUTS_NEEDING_D = ("log_d", "log_d_next", "logit_d")
REFERENCES = ("failures", "demos")
ENV_REWARDS = ("sparse", "dense")

# config.shaping: every method parameter, with its default, what it does, and for a choice its
# allowed values.
SHAPING = {
    "lambda1": (0.1, "Weight of log D in rlff and pofd (the paper's lambda_1)."),
    "use_discriminator": (True, "rlff: keep the lambda1 log D term (off = ablation)."),
    "use_advantage": (True, "rlff: keep the sigmoid(A) term (off = ablation)."),
    "advantage": ("aux_critic", "rlff: A from an auxiliary critic trained on r + lambda1 log D "
                  "(aux_critic), or from the main critic (shared_critic, biased: for the record).",
                  ("aux_critic", "shared_critic")),
    "normalize_advantage": (False, "rlff: normalize A per batch before the sigmoid."),
    "advantage_form": ("sigmoid", "rlff: the paper's sigmoid(A), or centred: beta x the env "
                       "reward's running RMS x (sigmoid(A / std A) - 1/2), with V_aux fitted "
                       "on normalized targets (no alive bonus, in any task's units).",
                       ("sigmoid", "centred")),
    "beta": (1.0, "rlff, centred advantage term: its weight, in units of the env reward's "
             "running RMS per step."),
    "failure_term": ("additive", "rlff: the paper's lambda1 log D(s, a); potential: "
                     "gamma Phi(s') - Phi(s) with Phi = lambda1 log D(s) (needs "
                     "discriminator.state_only; a change of baseline, kept as the record); or "
                     "centred: lambda1 x the env reward's running RMS x (logit D - its batch "
                     "mean), which pays for nothing by itself.",
                     ("additive", "potential", "centred")),
    "env_reward_coef": (0.0, "gail: weight of the dense env reward (0 = pure imitation)."),
    "bonus": (0.5, "ppo-bonus: the constant added to every step's (scaled) reward, negative "
              "for a cost per step; by default the mean sigmoid term of rlff with its "
              "auxiliary critic (sigmoid(A) with A centred near 0; BUILD_NOTES)."),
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
  aux_reward: Callable | None = None
  equation: str = ""  # r' as the README's methods table prints it.
  # config.shaping fields only this method reads, declared as SHAPING's are. A field's default
  # must leave every other method as it was: a stored config that predates it reads as that.
  fields: dict = dataclasses.field(default_factory=dict)

  def __post_init__(self):
    if self.reference not in (None, *REFERENCES):
      raise ValueError(f"{self.name}: reference must be None or one of {REFERENCES}")
    if self.env_reward not in ENV_REWARDS:
      raise ValueError(f"{self.name}: env_reward must be one of {ENV_REWARDS}")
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


METHODS: dict[str, Method] = {}
VARIANTS: dict[str, dict] = {}


def register(method: Method) -> Method:
  """Adds `method` to METHODS and its own config.shaping fields (`Method.fields`) to SHAPING:
  the one call a method declared outside the table below needs (docs/extending.md)."""
  if method.name in METHODS or method.name in VARIANTS:
    raise ValueError(f"method {method.name!r} is already declared")
  taken = [name for name in method.fields if name in SHAPING]
  if taken:
    raise ValueError(f"{method.name}: config.shaping already has {taken}")
  SHAPING.update(method.fields)
  METHODS[method.name] = method
  return method


def _declare(*methods: Method) -> None:
  for method in methods:
    register(method)


_declare(
    # The paper's objective (Eq. 3, 5) keeps -H(pi) against the discriminator term, which
    # otherwise rewards a policy for looking unlike random actions, i.e. for shrinking its std.
    Method("rlff", rewards.rlff_reward, reference="failures",
           defaults={"ppo.entropy_coef": 0.01}, aux_reward=rewards.rlff_base_reward,
           metrics=("reward/disc_bonus", "reward/advantage_bonus", "loss/aux_value",
                    "reward/disc_bonus_scale_ratio", "reward/advantage_bonus_scale_ratio",
                    "reward/advantage_bonus_std", "reward/advantage_bonus_first_tenth",
                    "reward/advantage_bonus_last_tenth"),
           description="The paper's: away from failed experiences, Eq. 4.",
           equation="r + λ1·log D(s,a) + sigmoid(Â(s,a))"),
    Method("ppo", rewards.ppo_reward, description="PPO on the environment reward.",
           equation="r (sparse for α > 1)"),
    Method("pofd", rewards.pofd_reward, reference="demos",
           metrics=("reward/disc_bonus", "reward/disc_bonus_scale_ratio"),
           description="Kang et al. 2018: toward expert demonstrations.",
           equation="r − λ1·log D(s,a)"),
    Method("gail", rewards.gail_reward, reference="demos", env_reward="dense",
           metrics=("reward/disc_bonus", "reward/disc_bonus_scale_ratio"),
           description="Ho & Ermon 2016: imitation.",
           equation="coef·r_dense − log D(s,a)"),
    Method("ppo-bonus", rewards.bonus_reward,
           metrics=("reward/constant_bonus", "reward/constant_bonus_scale_ratio"),
           description="Control: PPO on r + a constant per step (shaping.bonus).",
           equation="r + c, a constant per step"),
)

# Named variants: a method with settings of its own, usable wherever a method name is (a sweep's
# methods, the config string's method=...).
VARIANTS.update({
    "ppo-dense": {"method": "ppo", "alpha": 1},
    # Chosen on the tuning seeds 100-104 by the rule RESULTS states ("What failures add"), as
    # configs/sweeps/failures_tuning.py's rlff-own-pot-gp: failures from the run's own failed
    # episodes, a state-only D kept smooth by a gradient penalty, the potential-based failure
    # term and the centred advantage term. The best of the candidates, not one above sparse ppo
    # there: P(> ppo) over three tasks 0.37 [0.17, 0.60].
    "rlff-plus": {"method": "rlff",
                  "failures": {"own_episodes": True, "own_margin": 0.5},
                  "discriminator": {"state_only": True, "gradient_penalty": 10.0},
                  "shaping": {"advantage_form": "centred", "beta": 1.0,
                              "failure_term": "potential"}},
    # Chosen on the tuning seeds 100-102 by the rule RESULTS states ("Where sparse reward costs
    # something"), as configs/sweeps/relative_tuning.py's rel-q25-l1: D on the run's worst
    # quarter of recent episodes and the 50 steps before each fall against the rest of its
    # samples, and the centred failure term alone, which pays for neither surviving nor ending.
    "rlff-relative": {"method": "rlff",
                      "failures": {"relative": True, "worst_share": 0.25, "fall_steps": 50},
                      "shaping": {"failure_term": "centred", "lambda1": 0.1,
                                  "use_advantage": False}},
})
# Defaults every method gets unless its entry sets its own.
COMMON_DEFAULTS = {"ppo.entropy_coef": 0.0}


def flatten(settings: dict, prefix: str = "") -> dict:
  """{"shaping": {"advantage": x}} -> {"shaping.advantage": x}: a variant's settings may nest
  the way a config does (config files cannot spell dotted keys)."""
  out = {}
  for key, value in settings.items():
    if isinstance(value, dict):
      out.update(flatten(value, f"{prefix}{key}."))
    else:
      out[f"{prefix}{key}"] = value
  return out


def variant_fields(name: str) -> dict:
  """The config fields a registered variant sets, dotted, its method among them."""
  return flatten(VARIANTS[name])


def get(name: str) -> Method:
  return METHODS[name]


def defaults(name: str) -> dict:
  return {**COMMON_DEFAULTS, **METHODS[name].defaults}


REFERENCE_TEXT = {None: "none", "failures": "failed experiences", "demos": "expert demos"}


def markdown_table() -> str:
  """The README's methods table, made from this registry so the two cannot drift
  (tests/methods/test_registry.py checks the README holds it)."""
  lines = ["| method | reference data | reward the policy is trained on | what it is |",
           "|---|---|---|---|"]
  for m in METHODS.values():
    lines.append(f"| `{m.name}` | {REFERENCE_TEXT[m.reference]} | {m.equation} | "
                 f"{m.description} |")
  return "\n".join(lines)


def with_markdown_table(readme: str) -> str:
  """`readme` with its methods table (from its header row to the first blank line after it)
  replaced by this registry's."""
  start = readme.index("| method | reference data |")
  end = readme.index("\n\n", start)
  return readme[:start] + markdown_table() + readme[end:]


def metric_names() -> tuple[str, ...]:
  """Every column any method logs, in registry order (the metrics file keeps them all, so runs
  of different methods share one column list)."""
  return tuple(dict.fromkeys(m for method in METHODS.values() for m in method.metrics))


def uses_dense_reward(name: str) -> bool:
  """Whether the method trains on the dense reward whatever alpha says (figures label it so)."""
  return METHODS[name].env_reward == "dense"
