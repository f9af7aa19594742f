"""The pilot's second half: dm_control's natively sparse tasks against their dense twins, tuning
seeds only (100-102; never reported as a test result).

  python launch/sweep.py --sweep=configs/sweeps/native_sparse_pilot.py --root=runs/sparsity_pilot
  python launch/sweep.py --sweep=configs/sweeps/native_sparse_pilot.py --root=runs/sparsity_pilot \
      --tasks=ball_in_cup-catch --methods=ppo                 # a sparse task with no dense twin

Arms, every one judged by the sparse task's own return:

  ppo        PPO on the sparse task (alpha 1: its reward is sparse already)
  ppo-twin   PPO trained on the dense twin's reward and evaluated on the sparse task
             (eval.task): the ceiling

The settings and the rule that picks among them: configs/sweeps/sparsity_pilot.py.
"""

from configs.sweeps import default

TWINS = {"cartpole-swingup_sparse": "cartpole-swingup", "acrobot-swingup_sparse": "acrobot-swingup"}


def get_config():
  c = default.get_config()
  c.tasks = tuple(TWINS)
  c.methods = ("ppo", "ppo-twin")
  c.seeds = (100, 101, 102)
  c.alphas = (1,)
  c.settings = ("ppo.entropy_coef=0.01",)
  c.variants["ppo-twin"] = {"method": "ppo", "per_task": {
      sparse: {"task": dense, "eval": {"task": sparse}} for sparse, dense in TWINS.items()}}
  return c
