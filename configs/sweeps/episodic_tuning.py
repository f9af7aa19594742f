r"""Tuning the field's methods for episodic reward and the contrast arm, on tuning seeds only
(100-102; nothing here is reported as a test result). The rule that chooses, stated before the
first run: RESULTS, "Do failures help?", "Failures against the field's methods: the plan" (whole
in docs/results-archive.md, "The seeds 80-89 test: its plan, whole").

  python launch/sweep.py --sweep=configs/sweeps/episodic_tuning.py:sil --root=runs/episodic_tuning
  ... the same with :rrd, :ircr, :self-imitation, :contrast

The benchmark is the failures test's `end` setting (accumulate at alpha 1000: the whole return
on an episode's last step) on its five tasks; sparse and dense PPO are the pilot's runs on the
same seeds (configs/sweeps/sparsity_pilot.py, results/runs/sparsity_pilot.tar.xz). Every arm at
entropy 0.01, as every arm of the failures test. At most three candidates a method, its paper's
settings (the registry's defaults) first; each name ends in -end:

  sil-paper      PPO+SIL's: loss weight 0.1, 10 updates of 512, value weight 0.01
  sil-w1         loss weight 1 (A2C+SIL's)
  sil-n40        40 updates an iteration
  rrd-paper      PPO on R_hat alone, K = 64
  rrd-env        PPO on r + R_hat
  rrd-k16        K = 16
  ircr-paper     64 recent and 16 best episodes
  ircr-wide      256 recent and 64 best
  ircr-narrow    16 recent and 4 best
  si-paper       GASIL's r - lambda1 log D, lambda1 0.1, K 10
  si-l1          lambda1 1
  si-centred     the centred term, lambda1 0.1
  contrast-q25-l1   D: the window's best quarter (label 1) against its worst quarter and fall
                    tails (label 0); the centred term, lambda1 0.1
  contrast-q10-l1   the best and worst tenth
  contrast-q25-l3   lambda1 0.3

The table the rule reads, the pilot's runs under the same root (a candidate's share of the gap
per setting and their mean; training episodes' return minus length for the standing check):

  python launch/plot.py --runs=runs/episodic_tuning,runs/sparsity_pilot --group_by=arm \
      --tasks=walker-walk,cheetah-run,Walker2d-v5,HalfCheetah-v5,Hopper-v5 \
      --seeds=100,101,102 --out=results --name=episodic_tuning --gaps="$(python -c '
  from configs.sweeps.episodic_tuning import gaps; print(gaps())')"
"""

from configs.sweeps import default
from configs.sweeps import sparsity_pilot

END = {"alpha": 1000, "sparse_mode": "accumulate"}


def contrast(worst_share: float, lambda1: float) -> dict:
  """The contrast arm's shape: failures relative to the run, D's other class the run's best
  episodes, the centred failure term alone."""
  return {"method": "rlff",
          "failures": {"relative": True, "worst_share": worst_share, "fall_steps": 50,
                       "other_class": "best"},
          "shaping": {"failure_term": "centred", "lambda1": lambda1, "use_advantage": False}}


CANDIDATES = {
    "sil": {"sil-paper": {"method": "sil"},
            "sil-w1": {"method": "sil", "shaping": {"sil_loss_weight": 1.0}},
            "sil-n40": {"method": "sil", "shaping": {"sil_updates": 40}}},
    "rrd": {"rrd-paper": {"method": "rrd"},
            "rrd-env": {"method": "rrd", "shaping": {"rrd_with_env_reward": True}},
            "rrd-k16": {"method": "rrd", "shaping": {"rrd_samples": 16}}},
    "ircr": {"ircr-paper": {"method": "ircr"},
             "ircr-wide": {"method": "ircr", "shaping": {"ircr_recent_episodes": 256,
                                                         "ircr_best_episodes": 64}},
             "ircr-narrow": {"method": "ircr", "shaping": {"ircr_recent_episodes": 16,
                                                           "ircr_best_episodes": 4}}},
    "self-imitation": {
        "si-paper": {"method": "self-imitation"},
        "si-l1": {"method": "self-imitation", "shaping": {"lambda1": 1.0}},
        "si-centred": {"method": "self-imitation", "shaping": {"imitation_form": "centred"}}},
    "contrast": {"contrast-q25-l1": contrast(0.25, 0.1), "contrast-q10-l1": contrast(0.1, 0.1),
                 "contrast-q25-l3": contrast(0.25, 0.3)},
}


# What the rule chose, method by method, as its tuning finished (RESULTS; each registered as a
# variant of the same name with its golden file).
CHOSEN = {"ircr": "ircr-narrow", "rrd": "rrd-paper", "sil": "sil-n40",
          "self-imitation": "si-l1", "contrast": "contrast-q25-l3"}


def gaps() -> str:
  """plot.py's --gaps for every candidate of every method."""
  return ",".join(f"{name}={name}-end:ppo-end:ppo-dense"
                  for candidates in CANDIDATES.values() for name in candidates)


def get_config(method: str = "sil"):
  if method not in CANDIDATES:
    raise ValueError(f"method must be one of {', '.join(CANDIDATES)}, got {method!r}")
  c = default.get_config()
  c.tasks = sparsity_pilot.TASKS
  c.seeds = (100, 101, 102)
  c.alphas = (1,)  # Each variant sets its own.
  c.settings = ("ppo.entropy_coef=0.01",)
  for name, fields in CANDIDATES[method].items():
    c.variants[f"{name}-end"] = {**fields, **END}
  c.methods = tuple(f"{name}-end" for name in CANDIDATES[method])
  return c
