r"""The paper's Fig. 1 and Fig. 2 on its own benchmark, Gymnasium's MuJoCo tasks.

  python launch/sweep.py --sweep=configs/sweeps/gym_fig1.py --root=runs/gym_fig1
  python launch/sweep.py --sweep=configs/sweeps/gym_fig1.py --root=runs/gym_fig1 \
      --methods=rlff --alphas=5,15,20                        # Fig. 2, beside Fig. 1's alpha 10

Every arm on the footing of the sound comparison (configs/sweeps/sound_rlff.py): the fixed rlff,
the same entropy bonus for every arm, seeds nothing was tuned on. The demonstration and failure
sets are the shipped ones, made from each task's dense-PPO expert.
"""

from configs.sweeps import default


def get_config():
  c = default.get_config()
  c.tasks = ("HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Humanoid-v5")
  c.methods = ("ppo-dense", "ppo", "gail", "pofd", "rlff")
  c.seeds = (30, 31, 32, 33, 34)
  c.alphas = (10,)
  c.settings = ("ppo.entropy_coef=0.01",)
  return c
