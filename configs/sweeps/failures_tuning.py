"""Choosing what failures rlff learns from, on the tuning seeds only (docs/results-archive.md,
"What failures add").

  python launch/sweep.py --sweep=configs/sweeps/failures_tuning.py --root=runs/failures_tuning

Three tasks that span what is known (Walker2d-v5 and Hopper-v5, where an alive bonus decides;
cheetah-run, where it hurts), seeds 100-104, alpha 10, the same settings on every task. Every
candidate is a variant of rlff, so the table of candidates is this file; the paper's rlff and
sparse PPO run beside them on the same seeds. Each piece enters alone first, then together:

  rlff-centred    the advantage term centred and in the env reward's units (V_aux normalized)
  rlff-own        + failures from the run's own failed episodes (D(s, a), additive term)
  rlff-own-s      + D(s) with label smoothing 0.1, the additive term
  rlff-own-pot    + D(s), label smoothing 0.1, the potential-based term
  rlff-own-pot-gp the same with a gradient penalty (10) in place of label smoothing
  rlff-rp-pot     failures from a random policy instead of the run's own, D(s), potential
"""

from configs.sweeps import default

CENTRED = {"advantage_form": "centred", "beta": 1.0}
OWN = {"own_episodes": True, "own_margin": 0.5}
STATE_SMOOTHED = {"state_only": True, "label_smoothing": 0.1}


def get_config():
  c = default.get_config()
  c.tasks = ("Walker2d-v5", "Hopper-v5", "cheetah-run")
  c.methods = ("ppo", "rlff", "rlff-centred", "rlff-own", "rlff-own-s", "rlff-own-pot",
               "rlff-own-pot-gp", "rlff-rp-pot")
  c.seeds = (100, 101, 102, 103, 104)
  c.alphas = (10,)
  c.settings = ("ppo.entropy_coef=0.01",)
  c.variants["rlff-centred"] = {"method": "rlff", "shaping": CENTRED}
  c.variants["rlff-own"] = {"method": "rlff", "shaping": CENTRED, "failures": OWN}
  c.variants["rlff-own-s"] = {"method": "rlff", "shaping": CENTRED, "failures": OWN,
                              "discriminator": STATE_SMOOTHED}
  c.variants["rlff-own-pot"] = {"method": "rlff", "failures": OWN,
                                "shaping": {**CENTRED, "failure_term": "potential"},
                                "discriminator": STATE_SMOOTHED}
  c.variants["rlff-own-pot-gp"] = {"method": "rlff", "failures": OWN,
                                   "shaping": {**CENTRED, "failure_term": "potential"},
                                   "discriminator": {"state_only": True,
                                                     "gradient_penalty": 10.0}}
  c.variants["rlff-rp-pot"] = {"method": "rlff", "failures": {"generator": "random_policy"},
                               "shaping": {**CENTRED, "failure_term": "potential"},
                               "discriminator": STATE_SMOOTHED}
  return c
