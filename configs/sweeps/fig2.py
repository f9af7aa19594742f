"""The paper's Fig. 2: rlff across the sparsity alpha.

  python launch/sweep.py --sweep=configs/sweeps/fig2.py --root=runs/fig2
"""

from configs.sweeps import default


def get_config():
  c = default.get_config()
  c.tasks = ("walker-walk", "cheetah-run")
  c.methods = ("rlff",)
  c.seeds = (0, 1, 2, 3, 4)
  c.alphas = (5, 10, 15, 20)
  return c
