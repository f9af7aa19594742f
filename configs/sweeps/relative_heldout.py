"""The test of failures relative to the run, on seeds 60-69, which nothing was chosen on (its
result: RESULTS, "Do failures help?"; its comparisons, stated before it ran: "Where sparse reward
costs something").

  python launch/sweep.py --sweep=configs/sweeps/relative_heldout.py:end --root=runs/test
  python launch/sweep.py --sweep=configs/sweeps/relative_heldout.py:sample50 --root=runs/test

An optional second word names another candidate of configs/sweeps/relative_tuning.py (e.g.
`end,q10-l1`); by default the one its rule chose (relative_tuning.CHOSEN, q25-l1). Arms on each of
the benchmark's settings (the tuning's, `end` and `sample50`):

  rel-<candidate>-<setting>            the chosen arm
  rel-<candidate>-<setting>-shuffled   its control: as many episodes and fall tails labelled
                                       failed, picked at random
  ppo-end | ppo-sample50               sparse PPO
  ppo-dense                            the ceiling (with `end`, once a task)
  rlff-<setting>                       the paper's rlff on the shipped failure sets
"""

from configs.sweeps import default
from configs.sweeps import relative_tuning as tuning

SPARSE = {"end": "ppo-end", "sample50": "ppo-sample50"}


def get_config(words: str = "end"):
  setting, _, candidate = words.partition(",")
  candidate = candidate or tuning.CHOSEN
  if setting not in tuning.SETTINGS or candidate not in tuning.CANDIDATES:
    raise ValueError(f"give SETTING,CANDIDATE with SETTING one of {', '.join(tuning.SETTINGS)} "
                     f"and CANDIDATE one of {', '.join(tuning.CANDIDATES)}; got {words!r}")
  s, suffix = tuning.SETTINGS[setting], tuning.SUFFIX[setting]
  form = {"alpha": s["alpha"], "sparse_mode": s["sparse_mode"]}
  chosen = {**tuning.relative(*tuning.CANDIDATES[candidate]), **form}
  c = default.get_config()
  c.tasks = s["tasks"]
  c.seeds = tuple(range(60, 70))
  c.alphas = (1,)  # Each arm sets its own.
  c.settings = ("ppo.entropy_coef=0.01",)
  arm = f"rel-{candidate}-{suffix}"
  c.variants[arm] = chosen
  c.variants[f"{arm}-shuffled"] = {**chosen,
                                   "failures": {**chosen["failures"], "labels": "shuffled"}}
  c.variants[SPARSE[setting]] = {"method": "ppo", **form}
  c.variants[f"rlff-{suffix}"] = {"method": "rlff", **form}
  c.methods = (arm, f"{arm}-shuffled", SPARSE[setting], f"rlff-{suffix}",
               *(("ppo-dense",) if setting == "end" else ()))
  return c
