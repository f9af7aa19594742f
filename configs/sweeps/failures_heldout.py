"""The test of what failed experiences add (docs/results-archive.md, "What failures add"), on
seeds nothing was chosen on.

  python launch/sweep.py --sweep=configs/sweeps/failures_heldout.py --root=runs/failures_test

All eight tasks, alpha 10, 1M steps, seeds 50-59, every arm on the same PPO settings (entropy
0.01, rlff's). The arms, and the comparisons they are judged by, were stated before any ran:

  ppo             sparse PPO
  rlff            the paper's
  rlff-plus       the configuration chosen on the tuning seeds (rlff.methods.registry.VARIANTS)
  rlff-plus-no-d  the same with the failure term left out of the reward: D is trained and
                  logged as in rlff-plus, so only the failures' information is taken away
  rlff-plus-bonus ppo plus a constant per step equal to rlff-plus's mean shaping term on that
                  task (reward/disc_bonus + reward/advantage_bonus over all of training, the
                  mean over its ten seeds): is the term more than its mean? Its values come
                  from rlff-plus's test runs, so it runs after them (BONUS below).
"""

from configs.sweeps import default
from rlff.methods.registry import VARIANTS

TASKS = ("walker-walk", "cheetah-run", "hopper-hop", "humanoid-walk",
         "HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Humanoid-v5")
# rlff-plus's mean shaping term per task, the sum of the two columns of
#   python launch/plot.py --runs=<root> --group_by=arm --labels=rlff-plus --name=failures_bonus \
#       --diagnostics=reward/disc_bonus,reward/advantage_bonus --diagnostics_fraction=1
# on its ten test runs of that task; a task enters once they have all finished.
BONUS = {
    "cheetah-run": 0.000543,  # 0.00069 + -0.000147, measured 2026-12-17
    "Hopper-v5": 0.000806,  # 0.0011026 + -0.0002970, measured 2026-12-17
    "Walker2d-v5": 0.001498,  # 0.0010829 + 0.0004150, measured 2026-12-18
    "HalfCheetah-v5": 0.001443,  # 0.0007181 + 0.0007253, measured 2026-12-18
    "walker-walk": 0.000284,  # 0.0006360 + -0.0003525, measured 2026-12-18
    "hopper-hop": -0.000063,  # 0.0006481 + -0.0007112, measured 2026-12-18: a cost per step
    "humanoid-walk": 0.000786,  # 0.0006854 + 0.0001008, measured 2026-12-18
    "Humanoid-v5": 0.002713,  # 0.0016085 + 0.0011047, measured 2026-12-18
}


def _without_failure_term(variant: dict) -> dict:
  shaping = {**variant.get("shaping", {}), "use_discriminator": False}
  return {**variant, "shaping": shaping}


def get_config():
  c = default.get_config()
  c.tasks = TASKS
  c.methods = ("ppo", "rlff", "rlff-plus", "rlff-plus-no-d")
  c.seeds = tuple(range(50, 60))
  c.alphas = (10,)
  # Eager: the test's runs were made before the compiled step existed, and all keep its math.
  c.settings = ("ppo.entropy_coef=0.01", "runtime.compiled_update=false")
  c.variants["rlff-plus-no-d"] = _without_failure_term(VARIANTS["rlff-plus"])
  c.variants["rlff-plus-bonus"] = {
      "method": "ppo-bonus",
      "per_task": {task: {"shaping": {"bonus": bonus}} for task, bonus in BONUS.items()}}
  return c
