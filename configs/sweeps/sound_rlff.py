r"""rlff made sound, against its controls, every arm on the same PPO settings.

  python launch/sweep.py --sweep=configs/sweeps/sound_rlff.py --root=runs/sound
  python launch/sweep.py --sweep=configs/sweeps/sound_rlff.py --methods=ppo,rlff \
      --sparse_modes=sample --root=runs/sound                  # the sample-mode arms

Arms: sparse PPO; rlff (auxiliary critic); rlff as first implemented (shared critic); rlff
without the discriminator term; rlff without the sigmoid term; PPO plus a constant per step;
rlff and that constant with `ppo.scale_after_shaping` (`-scaled`: the terms meet the
environment reward in its own units, as in configs/sweeps/gym_alive.py).
Every arm runs with the entropy bonus of the paper's objective (the -H(pi) term, 0.01), so the
arms differ only in their reward.
"""

from configs.sweeps import default


def get_config():
  c = default.get_config()
  c.tasks = ("walker-walk", "cheetah-run")
  c.methods = ("ppo", "rlff", "rlff-shared", "rlff-no-d", "rlff-no-sigmoid", "ppo-bonus")
  c.seeds = (30, 31, 32, 33, 34)  # Never tuned on: the PPO defaults were chosen on 0-4 and
                                  # 100-104, the held-out baseline reported on 20-29.
  c.alphas = (10,)
  c.settings = ("ppo.entropy_coef=0.01",)
  c.variants["rlff-shared"] = {"method": "rlff", "shaping": {"advantage": "shared_critic"}}
  c.variants["rlff-no-d"] = {"method": "rlff", "shaping": {"use_discriminator": False}}
  c.variants["rlff-no-sigmoid"] = {"method": "rlff", "shaping": {"use_advantage": False}}
  for method in ("rlff", "ppo-bonus"):
    c.variants[f"{method}-scaled"] = {"method": method, "ppo": {"scale_after_shaping": True}}
  return c
