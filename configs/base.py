"""Every default of rlff. Every field is declared once, as an rlff.fields.Field entry beside the
code that reads it, with what it does and what it takes: the run's own fields (task, method,
seed, steps, alpha, sparse_mode, variant) and each group:

  task, method, seed, ... (RUN)       rlff/training/fields.py
  ppo, network                        rlff/agent/fields.py
  failures                            rlff/failures/fields.py
  shaping, discriminator              rlff/methods/fields.py (a method's own: its registry entry)
  runtime, eval, checkpoint, gym, demos  rlff/training/fields.py

so a group's defaults, its checks and the values an older run's config reads as come from one
place (`python -c "from rlff.training.fields import GROUPS; print(GROUPS['ppo'])"` lists one).
Domain files (`configs/walker.py`, ...) start from `get_base_config` and apply the config string.
"""

import ml_collections

from rlff import fields
from rlff.training.config import apply_config_string, validate
from rlff.training.fields import GROUPS, RUN


def get_base_config() -> ml_collections.ConfigDict:
  """Every default: the run's own fields, then each declared group at its defaults."""
  c = fields.group(RUN)
  for name, declared in GROUPS.items():
    c[name] = fields.group(declared)
  return c


def make_config(domain: str, default_task: str, arg: str | None):
  config = get_base_config()
  config.task = f"{domain}-{default_task}"
  apply_config_string(config, domain, arg)
  return validate(config)


def make_gym_config(task: str, arg: str | None):
  """A Gymnasium MuJoCo task's config: the same defaults, the same config string."""
  config = get_base_config()
  config.task = task
  apply_config_string(config, task.rsplit("-v", 1)[0], arg)
  return validate(config)


def get_config(arg=None):
  """Any suite task from the config string, e.g. `configs/base.py:task=cartpole-balance`."""
  return make_config("walker", "walk", arg)
