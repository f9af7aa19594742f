"""PPO tuning on walker-walk, dense reward, tuning seeds only (100-104: never reported as a
result). Each variant is the shipped defaults with one lever moved. The table that chose the
defaults is in BUILD_NOTES before `1d9b257`: `git show 1d9b257^:BUILD_NOTES.md`, "PPO defaults
on tuning seeds".

  python launch/sweep.py --sweep=configs/sweeps/tune_ppo.py --root=runs/tune_ppo
  python launch/sweep.py --sweep=configs/sweeps/tune_ppo.py --root=runs/tune_ppo --methods=sdstd

`ppo` is the shipped defaults themselves (the base every variant is compared with).
"""

from configs.sweeps import default

CANDIDATES = {
    "sdstd": {"network": {"state_dependent_std": True}},      # log std from a head of the policy.
    "noobsnorm": {"network": {"normalize_observations": False}},  # Raw observations.
    "norewscale": {"ppo": {"scale_rewards": False}},           # The reward in its own units.
    "ep5": {"ppo": {"epochs": 5}},                             # Half the passes (and learner time).
    # Half the passes with a larger step, so that an iteration moves the policy about as far.
    "ep5lr15": {"ppo": {"epochs": 5, "learning_rate": 1.5e-3}},
    "ep5lr2": {"ppo": {"epochs": 5, "learning_rate": 2e-3}},
}


def get_config():
  c = default.get_config()
  c.tasks = ("walker-walk",)
  c.methods = ("ppo", *CANDIDATES)
  c.seeds = (100, 101, 102, 103, 104)
  c.alphas = (1,)
  for name, setting in CANDIDATES.items():
    c.variants[name] = {"method": "ppo", **setting}
  return c
