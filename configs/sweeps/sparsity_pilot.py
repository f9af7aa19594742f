"""The pilot that picks the settings where sparse reward costs something: dense against sparse
PPO, tuning seeds only (100-102; never reported as a test result).

  python launch/sweep.py --sweep=configs/sweeps/sparsity_pilot.py --root=runs/sparsity_pilot

A setting enters the failures benchmark when dense PPO is above sparse PPO with the intervals of
their final returns apart (RESULTS, "Where sparse reward costs something"). Arms, on the paper's
tasks:

  ppo-dense        alpha 1: the ceiling
  ppo-sample50     sample mode, alpha 50: only every 50th step's reward is delivered
  ppo-end          accumulate, alpha 1000: the whole return on the episode's last step

Every arm on the PPO settings the failures test runs (entropy 0.01, rlff's own).
"""

from configs.sweeps import default

TASKS = ("walker-walk", "cheetah-run", "Walker2d-v5", "Hopper-v5", "HalfCheetah-v5")


def get_config():
  c = default.get_config()
  c.tasks = TASKS
  c.methods = ("ppo-dense", "ppo-sample50", "ppo-end")
  c.seeds = (100, 101, 102)
  c.alphas = (1,)
  c.settings = ("ppo.entropy_coef=0.01",)
  c.variants["ppo-sample50"] = {"method": "ppo", "alpha": 50, "sparse_mode": "sample"}
  c.variants["ppo-end"] = {"method": "ppo", "alpha": 1000}
  return c
