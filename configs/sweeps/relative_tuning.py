"""Choosing q and lambda1 for failures relative to the run, on tuning seeds only (RESULTS, "Do
failures help?"; nothing here is reported as a test result).

  python launch/sweep.py --sweep=configs/sweeps/relative_tuning.py:end --root=runs/tuning
  python launch/sweep.py --sweep=configs/sweeps/relative_tuning.py:sample50 --root=runs/tuning

The benchmark's settings are the pilot's that passed (configs/sweeps/sparsity_pilot.py): `end`
(accumulate, alpha 1000) on its five tasks, `sample50` (sample mode, alpha 50) on Walker2d-v5
and HalfCheetah-v5. The two halves write to one root, and sparse and dense PPO come from the
pilot's runs on the same seeds. Each candidate is rlff with failures relative to the run and the
centred failure term, no advantage term, N = 50 fall steps; its name says q and lambda1:

  rel-q10-l1   q 0.1,  lambda1 0.1        rel-q25-l1   q 0.25, lambda1 0.1
  rel-q10-l3   q 0.1,  lambda1 0.3        rel-q25-l3   q 0.25, lambda1 0.3

followed by the setting (-end, -s50), since a variant carries its own alpha and sparse mode.
The numbers the rule chooses by (each candidate's share of the gap per setting and its mean
over the seven; its IQM beside sparse PPO's in the table), the pilot's runs under the same root:

  python launch/plot.py --runs=runs/tuning,runs/sparsity_pilot --group_by=arm \
      --tasks=walker-walk,cheetah-run,Walker2d-v5,HalfCheetah-v5,Hopper-v5 \
      --seeds=100,101,102 --out=results --name=relative_tuning --gaps="$(python -c '
  from configs.sweeps.relative_tuning import gaps; print(gaps())')"
"""

from configs.sweeps import default
from configs.sweeps import sparsity_pilot

SETTINGS = {
    "end": {"tasks": sparsity_pilot.TASKS, "alpha": 1000, "sparse_mode": "accumulate"},
    "sample50": {"tasks": ("Walker2d-v5", "HalfCheetah-v5"), "alpha": 50, "sparse_mode": "sample"},
}
SUFFIX = {"end": "end", "sample50": "s50"}
CANDIDATES = {"q10-l1": (0.1, 0.1), "q10-l3": (0.1, 0.3), "q25-l1": (0.25, 0.1),
              "q25-l3": (0.25, 0.3)}
CHOSEN = "q25-l1"  # By the rule, on 2026-12-23 (RESULTS); registered as rlff-relative.


def relative(worst_share: float, lambda1: float) -> dict:
  """The chosen arm's shape: rlff, D on the run's worst episodes and fall tails against the rest
  of its recent samples, the centred failure term alone."""
  return {"method": "rlff",
          "failures": {"relative": True, "worst_share": worst_share, "fall_steps": 50},
          "shaping": {"failure_term": "centred", "lambda1": lambda1, "use_advantage": False}}


def gaps() -> str:
  """plot.py's --gaps for every candidate on both settings (a sample-mode arm's label says so)."""
  triples = []
  for key in CANDIDATES:
    triples.append(f"{key}=rel-{key}-end:ppo-end:ppo-dense")
    triples.append(f"{key}=rel-{key}-s50 (sample):ppo-sample50 (sample):ppo-dense")
  return ",".join(triples)


def get_config(setting: str = "end"):
  if setting not in SETTINGS:
    raise ValueError(f"setting must be one of {', '.join(SETTINGS)}, got {setting!r}")
  s = SETTINGS[setting]
  c = default.get_config()
  c.tasks = s["tasks"]
  c.seeds = (100, 101, 102)
  c.alphas = (1,)  # Each variant sets its own.
  c.settings = ("ppo.entropy_coef=0.01",)
  names = []
  for key, (q, lambda1) in CANDIDATES.items():
    name = f"rel-{key}-{SUFFIX[setting]}"
    c.variants[name] = {**relative(q, lambda1), "alpha": s["alpha"],
                        "sparse_mode": s["sparse_mode"]}
    names.append(name)
  c.methods = tuple(names)
  return c
