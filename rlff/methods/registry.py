"""The one declaration of every method: add a method here (or `register` it), write its reward
function in rlff/methods/rewards.py, test it, and nothing else is edited (docs/extending.md).

Config validation, `resolve`, sweeps (methods and variants), the metrics file's columns and
the figures' labels all read this table. Each entry says:

  reward      its r' (rlff.methods.rewards), called with exactly the inputs and
              `config.shaping` fields its signature names
  reference   what its discriminator is trained against: "failures", "demos", "best" (the run's
              best episodes), or None
  env_reward  the environment reward it is defined on: "sparse" (alpha) or "dense"
  defaults    config fields it sets when the config leaves them unset (None)
  metrics     the reward/* terms its reward function logs
  aux_reward  a reward (without the method's own advantage term) whose returns an auxiliary
              critic V_aux is trained on; the reward function then reads `aux_value`
  part        what it keeps across iterations (rlff.methods.method.Part): a replay, a heap, a
              reward model; one that adds a loss to PPO's says so (`adds_loss`)

The config.shaping fields are declared once, as rlff.fields.Field entries: the shared ones in
rlff/methods/fields.py's SHAPING, a method's own in its `fields` (added to SHAPING by
`register`). The base config's `shaping` group, its validation and the value a stored config
that predates a field reads as (rlff.training.stored.added_fields) all come from there.
"""

from rlff.fields import Field
from rlff.methods import rewards
from rlff.methods.fields import SHAPING
from rlff.methods.method import (ENV_REWARDS, INPUTS, INPUTS_NEEDING_AUX, INPUTS_NEEDING_D,
                                 REFERENCES, Method, Part, inputs_of, parameters_of)

__all__ = ["ENV_REWARDS", "INPUTS", "INPUTS_NEEDING_AUX", "INPUTS_NEEDING_D", "METHODS",
           "REFERENCES", "SHAPING", "VARIANTS", "VARIANT_TEXT", "Method", "Part", "inputs_of",
           "parameters_of", "register", "variant"]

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


# The episodic methods' own knobs (config.shaping), each paper's setting the default.
_SIL_FIELDS = {
    "sil_updates": Field(10, "sil: SIL minibatch updates an iteration, after PPO's.", low=0,
                         integer=True),
    "sil_batch_size": Field(512, "sil: steps in a SIL minibatch.", low=1, integer=True),
    "sil_buffer_steps": Field(100_000, "sil: steps the replay keeps, oldest out first.", low=1,
                              integer=True),
    "sil_value_weight": Field(0.01, "sil: beta_v, the value term's weight.", low=0),
    "sil_loss_weight": Field(0.1, "sil: w, the weight of the SIL loss (PPO+SIL's).", low=0),
    "sil_priority_exponent": Field(0.6, "sil: minibatches drawn by ((R - V)+)^this.", low=0),
}
_IMITATION_FIELDS = {
    "imitation_top_k": Field(10, "self-imitation: K, the run's best episodes D is trained "
                             "against.", low=1, integer=True),
    "imitation_form": Field("additive", "self-imitation: GASIL's -lambda1 log D, or centred: "
                            "-lambda1 s_r (logit D - its batch mean), which pays for nothing "
                            "by itself.", choices=("additive", "centred")),
}
_IRCR_FIELDS = {
    "ircr_recent_episodes": Field(64, "ircr: the buffer of recent episodes.", low=1,
                                  integer=True),
    "ircr_best_episodes": Field(16, "ircr: the heap of the best episodes.", low=0,
                                integer=True),
    "ircr_updates": Field(10, "ircr: updates of the credit model an iteration.", low=0,
                          integer=True),
    "ircr_batch_size": Field(512, "ircr: steps in a credit-model minibatch.", low=1,
                             integer=True),
    "ircr_learning_rate": Field(3e-4, "ircr: Adam's, for the credit model.", low=0,
                                low_open=True),
}
_RRD_FIELDS = {
    "rrd_samples": Field(64, "rrd: K, the random steps of an episode whose mean R_hat is "
                         "fitted to G/T.", low=1, integer=True),
    "rrd_episodes": Field(256, "rrd: the buffer of recent finished episodes.", low=1,
                          integer=True),
    "rrd_updates": Field(10, "rrd: updates of the reward model an iteration.", low=0,
                         integer=True),
    "rrd_batch_episodes": Field(32, "rrd: episodes in a reward-model minibatch.", low=1,
                                integer=True),
    "rrd_learning_rate": Field(3e-4, "rrd: Adam's, for the reward model.", low=0,
                               low_open=True),
    "rrd_with_env_reward": Field(False, "rrd: PPO trains on r + R_hat instead of R_hat."),
}


def _declare(*methods: Method) -> None:
  for method in methods:
    register(method)


_declare(
    # The paper's objective (Eq. 3, 5) keeps -H(pi) against the discriminator term, which
    # otherwise rewards a policy for looking unlike random actions, i.e. for shrinking its std.
    Method("rlff", rewards.rlff_reward, reference="failures",
           defaults={"ppo.entropy_coef": 0.01}, aux_reward=rewards.rlff_base_reward,
           aux_gate="use_advantage",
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
    # The field's methods for episodic reward, each from its paper's settings (docs/extending.md).
    Method("sil", rewards.ppo_reward, part=Part("rlff.methods.sil", "SilReplay", adds_loss=True),
           metrics=("sil/buffer_steps", "sil/positive_share", "loss/sil_policy",
                    "loss/sil_value"),
           description="Oh et al. 2018: PPO+SIL, a loss imitating its own past steps whose "
                       "return beat V.",
           equation="r; loss + w(−log π(a|s)(R−V)+ + β½((R−V)+)²)",
           fields=_SIL_FIELDS),
    Method("self-imitation", rewards.self_imitation_reward, reference="best",
           metrics=("reward/disc_bonus", "reward/disc_bonus_scale_ratio",
                    "imitation/top_episodes", "imitation/top_return_min",
                    "imitation/top_return_max"),
           description="GASIL (Guo et al. 2018): toward the run's own top-K episodes.",
           equation="r − λ1·log D(s,a), D against the top-K episodes",
           fields=_IMITATION_FIELDS),
    Method("ircr", rewards.ircr_reward,
           part=Part("rlff.methods.ircr", "IrcrCredit", provides=("guidance_reward",)),
           metrics=("reward/guidance", "ircr/episodes", "ircr/return_min", "ircr/return_max",
                    "loss/ircr"),
           description="Gangwani et al. 2020: each step credited with its episode's normalised "
                       "return.",
           equation="(G − min G)/(max G − min G), fitted on finished episodes",
           fields=_IRCR_FIELDS),
    Method("rrd", rewards.rrd_reward,
           part=Part("rlff.methods.rrd", "ReturnDecomposition", provides=("model_reward",)),
           metrics=("reward/model", "rrd/episodes", "loss/rrd"),
           description="Ren et al. 2022: a reward model whose mean over K random steps is G/T.",
           equation="R̂(s,a) (or r + R̂)", fields=_RRD_FIELDS),
)

# Named variants: a method with settings of its own, usable wherever a method name is (a sweep's
# methods, the config string's method=...). Each is declared once, by `variant`, with the line
# the README's variants table shows.
VARIANT_TEXT: dict[str, str] = {}


def variant(name: str, description: str, fields: dict) -> None:
  """Adds the variant `name` of `fields["method"]`: `fields` nest the way a config does."""
  if name in METHODS or name in VARIANTS:
    raise ValueError(f"variant {name!r} is already declared")
  if fields.get("method") not in METHODS:
    raise ValueError(f"variant {name!r}: no method {fields.get('method')!r}")
  VARIANTS[name] = fields
  VARIANT_TEXT[name] = description


variant("ppo-dense", "PPO on the dense reward: every comparison's upper reference.",
        {"method": "ppo", "alpha": 1})
# Chosen on the tuning seeds 100-104 by the rule docs/results-archive.md states ("What failures
# add"), as configs/sweeps/failures_tuning.py's rlff-own-pot-gp. The best of the candidates,
# not one above sparse ppo there: P(> ppo) over three tasks 0.37 [0.17, 0.60].
variant("rlff-plus", "rlff on the run's own failed episodes, a state-only D kept smooth by a "
        "gradient penalty, the potential-based failure term and the centred advantage term.",
        {"method": "rlff",
         "failures": {"own_episodes": True, "own_margin": 0.5},
         "discriminator": {"state_only": True, "gradient_penalty": 10.0},
         "shaping": {"advantage_form": "centred", "beta": 1.0, "failure_term": "potential"}})
# Chosen on the tuning seeds 100-102 by the rule RESULTS states ("Where sparse reward costs
# something"), as configs/sweeps/relative_tuning.py's rel-q25-l1. Its entropy bonus is the one
# its tuning and test ran every arm with (their sweeps' settings), stated here so that it does
# not hang on rlff's own default; so for every variant chosen after it.
variant("rlff-relative", "rlff on failures relative to the run (its worst quarter of recent "
        "episodes and the 50 steps before each fall) with the centred failure term alone, which "
        "pays for neither surviving nor ending.",
        {"method": "rlff", "ppo": {"entropy_coef": 0.01},
         "failures": {"relative": True, "worst_share": 0.25, "fall_steps": 50},
         "shaping": {"failure_term": "centred", "lambda1": 0.1, "use_advantage": False}})
# The episodic methods as the rule RESULTS states ("The field's methods: the plan") chose them
# on the tuning seeds 100-102, each as configs/sweeps/episodic_tuning.py's candidate of the
# same name, at the entropy bonus that tuning ran every arm with.
variant("ircr-narrow", "IRCR's credit over the 16 most recent episodes and the 4 best.",
        {"method": "ircr", "ppo": {"entropy_coef": 0.01},
         "shaping": {"ircr_recent_episodes": 16, "ircr_best_episodes": 4}})
variant("rrd-paper", "RRD at its paper's settings: PPO on R̂ alone, K = 64.",
        {"method": "rrd", "ppo": {"entropy_coef": 0.01}})
# All three sil candidates recovered about none of the gap there.
variant("sil-n40", "PPO+SIL with 40 SIL updates an iteration, its paper's other settings.",
        {"method": "sil", "ppo": {"entropy_coef": 0.01}, "shaping": {"sil_updates": 40}})
# At its paper's lambda1 0.1 it stood still on both falling tasks there.
variant("si-l1", "GASIL's reward at λ1 = 1.",
        {"method": "self-imitation", "ppo": {"entropy_coef": 0.01}, "shaping": {"lambda1": 1.0}})
# And the arm made to use the run's successes and its failures together, chosen by the same
# rule; like every candidate of its own it stood still on both falling tasks there.
variant("contrast-q25-l3", "rlff with D telling the run's best quarter of recent episodes from "
        "its worst quarter and fall tails, and the centred failure term at λ1 = 0.3.",
        {"method": "rlff", "ppo": {"entropy_coef": 0.01},
         "failures": {"relative": True, "worst_share": 0.25, "fall_steps": 50,
                      "other_class": "best"},
         "shaping": {"failure_term": "centred", "lambda1": 0.3, "use_advantage": False}})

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


REFERENCE_TEXT = {None: "none", "failures": "failed experiences", "demos": "expert demos",
                  "best": "its own best episodes"}


def markdown_table() -> str:
  """The README's methods table, made from this registry so the two cannot drift
  (tests/methods/test_registry.py checks the README holds it)."""
  lines = ["| method | reference data | reward the policy is trained on | what it is |",
           "|---|---|---|---|"]
  for m in METHODS.values():
    lines.append(f"| `{m.name}` | {REFERENCE_TEXT[m.reference]} | {m.equation} | "
                 f"{m.description} |")
  return "\n".join(lines)


def variants_markdown_table() -> str:
  """The README's variants table, made from `variant`'s declarations as the methods table is."""
  lines = ["| variant | of | what it is | its settings |", "|---|---|---|---|"]
  for name, fields in VARIANTS.items():
    settings = ", ".join(f"`{key}={value}`" for key, value in flatten(fields).items()
                         if key != "method")
    lines.append(f"| `{name}` | `{fields['method']}` | {VARIANT_TEXT[name]} | {settings} |")
  return "\n".join(lines)


def with_markdown_table(readme: str) -> str:
  """`readme` with its methods and variants tables (each from its header row to the first
  blank line after it) replaced by this registry's."""
  for header, table in (("| method | reference data |", markdown_table()),
                        ("| variant | of |", variants_markdown_table())):
    start = readme.index(header)
    end = readme.index("\n\n", start)
    readme = readme[:start] + table + readme[end:]
  return readme


def metric_names() -> tuple[str, ...]:
  """Every column any method logs, in registry order (the metrics file keeps them all, so runs
  of different methods share one column list)."""
  return tuple(dict.fromkeys(m for method in METHODS.values() for m in method.metrics))


def uses_dense_reward(name: str) -> bool:
  """Whether the method trains on the dense reward whatever alpha says (figures label it so)."""
  return METHODS[name].env_reward == "dense"
