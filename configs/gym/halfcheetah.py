"""Gymnasium's HalfCheetah-v5 (the paper's benchmark). Config string: alpha, method, seed, task,
steps, sparse_mode; e.g. `python launch/run.py --config=configs/gym/halfcheetah.py:alpha=10`.

PPO defaults are the suite's (configs/base.py): not yet tuned on this family.
"""

from configs.base import make_gym_config


def get_config(arg=None):
  return make_gym_config("HalfCheetah-v5", arg)
