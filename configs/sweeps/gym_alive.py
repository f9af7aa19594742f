"""The experiment that says whether rlff's sigmoid term acts as an alive bonus.

  python launch/sweep.py --sweep=configs/sweeps/gym_alive.py --root=runs/gym_alive

Gymnasium's Walker2d-v5 and Hopper-v5 end an episode when the robot falls, so any positive
per-step reward is a reward for staying up. Arms: sparse PPO, rlff and PPO plus a constant per
step (`shaping.bonus`, the mean sigmoid term rlff logs, 0.50 on every dm_control run), each with
the fall ending the episode (the standard task) and with it switched off (`-noterm`; training
only, evaluation keeps the standard task). If rlff ~ ppo-bonus > ppo only with termination, the
sigmoid term is an alive bonus; if rlff > ppo-bonus, its advantage content matters.
The `-scaled` arms (rlff and ppo-bonus with `ppo.scale_after_shaping`: the terms meet the
environment reward in its own units, both divided by the return's running std) test why a
per-step term hurts here: it enters raw beside a reward PPO sees divided by that std.
Every arm at the same PPO settings (entropy 0.01, as configs/sweeps/sound_rlff.py).
"""

from configs.sweeps import default


def get_config():
  c = default.get_config()
  c.tasks = ("Walker2d-v5", "Hopper-v5")
  c.methods = ("ppo", "rlff", "ppo-bonus", "ppo-noterm", "rlff-noterm", "ppo-bonus-noterm",
               "rlff-scaled", "ppo-bonus-scaled")
  c.seeds = (30, 31, 32, 33, 34)  # Never tuned on.
  c.alphas = (10,)
  c.settings = ("ppo.entropy_coef=0.01",)
  for method in ("ppo", "rlff", "ppo-bonus"):
    c.variants[f"{method}-noterm"] = {"method": method,
                                      "gym": {"terminate_when_unhealthy": False}}
  for method in ("rlff", "ppo-bonus"):
    c.variants[f"{method}-scaled"] = {"method": method, "ppo": {"scale_after_shaping": True}}
  return c
