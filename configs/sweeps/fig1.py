"""The paper's Fig. 1: every method on each task at alpha = 10 (PPO dense as the reference).

  python launch/sweep.py --sweep=configs/sweeps/fig1.py --root=runs/fig1
"""

from configs.sweeps import default


def get_config():
  c = default.get_config()
  c.tasks = ("walker-walk", "cheetah-run")
  c.methods = ("ppo-dense", "ppo", "gail", "pofd", "rlff")
  c.seeds = (0, 1, 2, 3, 4)
  c.alphas = (10,)
  return c
