"""config.shaping and config.discriminator: every knob the methods read, declared once
(rlff.fields.Field). A method's own knobs are declared with it (`Method.fields`, added to
SHAPING by `registry.register`); the ones several methods share are here.

The base config's groups, their validation and what an older run's stored config reads as all
come from these dicts.
"""

from rlff.agent.fields import ACTIVATIONS
from rlff.fields import Field

SHAPING = {
    "lambda1": Field(0.1, "Weight of log D in rlff and pofd (the paper's lambda_1).", low=0),
    "use_discriminator": Field(True, "rlff: keep the lambda1 log D term (off = ablation)."),
    "use_advantage": Field(True, "rlff: keep the sigmoid(A) term (off = ablation)."),
    "advantage": Field("aux_critic", "rlff: A from an auxiliary critic trained on r + lambda1 "
                       "log D (aux_critic), or from the main critic (shared_critic, biased: for "
                       "the record).", choices=("aux_critic", "shared_critic")),
    "normalize_advantage": Field(False, "rlff: normalize A per batch before the sigmoid."),
    "advantage_form": Field("sigmoid", "rlff: the paper's sigmoid(A), or centred: beta x the env "
                            "reward's running RMS x (sigmoid(A / std A) - 1/2), with V_aux "
                            "fitted on normalized targets (no alive bonus, in any task's units).",
                            choices=("sigmoid", "centred")),
    "beta": Field(1.0, "rlff, centred advantage term: its weight, in units of the env reward's "
                  "running RMS per step.", low=0),
    "failure_term": Field("additive", "rlff: the paper's lambda1 log D(s, a); potential: "
                          "gamma Phi(s') - Phi(s) with Phi = lambda1 log D(s) (needs "
                          "discriminator.state_only; a change of baseline, kept as the record); "
                          "or centred: lambda1 x the env reward's running RMS x (logit D - its "
                          "batch mean), which pays for nothing by itself.",
                          choices=("additive", "potential", "centred")),
    "env_reward_coef": Field(0.0, "gail: weight of the dense env reward (0 = pure imitation).",
                             low=0),
    # No bound: a constant per step may be a cost, matching a shaping term whose mean is
    # negative on some tasks.
    "bonus": Field(0.5, "ppo-bonus: the constant added to every step's (scaled) reward, negative "
                   "for a cost per step; by default the mean sigmoid term of rlff with its "
                   "auxiliary critic (sigmoid(A) with A centred near 0)."),
}

DISCRIMINATOR = {
    "hidden": Field((64, 64), "MLP on (normalized observation, action), or observation only."),
    "activation": Field("tanh", "Between its hidden layers.", choices=ACTIVATIONS),
    "learning_rate": Field(3e-4, "Adam, constant over the run.", low=0, low_open=True),
    "epochs": Field(1, "Passes over each rollout per iteration.", low=1, integer=True),
    "batch_size": Field(512, "Half from the rollout, half from the reference set.", low=2,
                        integer=True),
    "gradient_penalty": Field(0.0, "Weight of (||grad f|| - 1)^2 at interpolates.", low=0),
    "label_smoothing": Field(0.0, "eps: targets 1 - eps (policy) and eps (reference), so D "
                             "cannot saturate (|logit| <= log((1 - eps) / eps)).", low=0,
                             high=0.5, high_open=True),
    "state_only": Field(False, "True: D(s), blind to the action (needed by "
                        "shaping.failure_term=potential, whose potential is log D(s))."),
}
