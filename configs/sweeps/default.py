"""The sweep launch/sweep.py runs without --sweep: rlff against sparse PPO on walker-walk.

Every field can be replaced by a flag (--tasks, --methods, ...) or by --sweep.<field>=...
"""

import ml_collections


def get_config():
  c = ml_collections.ConfigDict()
  c.tasks = ("walker-walk",)
  c.methods = ("ppo", "rlff")   # Method names or variant names (below, or ppo-dense).
  c.seeds = (0, 1, 2)
  c.alphas = (10,)
  c.sparse_modes = ("accumulate",)  # accumulate | sample (rlff.envs.sparse).
  c.steps = 1_000_000
  c.settings = ()               # ("ppo.learning_rate=3e-4", ...): for every run.
  # Named variants: a method with its own settings, beside rlff.methods.registry.VARIANTS
  # (ppo-dense: method ppo at alpha 1).
  c.variants = ml_collections.ConfigDict()
  return c
