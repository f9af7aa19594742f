"""cheetah (cheetah-run by default).

Config string: alpha, method, seed, task, steps, sparse_mode."""

from configs.base import make_config


def get_config(arg=None):
  return make_config("cheetah", "run", arg)
