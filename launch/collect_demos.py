r"""Roll out a trained run's policy deterministically and write a demonstration file.

  python launch/collect_demos.py --run_dir=runs/walker-walk/ppo-alpha1/seed0 --episodes=10 \
      --out=demos/walker-walk.npz

The run may be rlff's (its policy's mean action, with its own observation normalizer) or a SAC
expert of launch/train_expert.py (its deterministic action), on the dense reward. The file's
metadata names the learner, the run, the checkpoint and its step, and the per-episode returns.
"""

import _bootstrap  # noqa: F401  (puts the checkout on sys.path first)

from absl import flags

from rlff.data import demos, experts, sac_experts
from rlff.training import cli, rundirs

_RUN_DIR = flags.DEFINE_string("run_dir", None, "Run directory of the expert.", required=True)
_EPISODES = flags.DEFINE_integer("episodes", 10, "Episodes to record.", lower_bound=1)
_OUT = flags.DEFINE_string("out", None, "Output .npz file.", required=True)
_CHECKPOINT = flags.DEFINE_string("checkpoint", "best",
                                  "best (highest evaluation; latest if none), latest, or a path.")
_SEED = flags.DEFINE_integer("seed", 0, "Seeds the episodes' start states.", lower_bound=0)
_FORCE = flags.DEFINE_bool("force", False, "Replace --out if it exists.")
_QUANTIZED = flags.DEFINE_bool("quantized", False, "Store the observations as 16-bit codes over "
                               "each column's range: half the bytes for a wide observation "
                               "(Humanoid-v5's ships so), read as float32.")


def main(argv):
  del argv
  out = cli.output_path(_OUT.value, _FORCE.value)
  if sac_experts.is_sac_expert(_RUN_DIR.value):
    act, info, task = sac_experts.load_actor(_RUN_DIR.value, _CHECKPOINT.value)
    info = {"run_dir": str(_RUN_DIR.value), **info}
    data = experts.expert_of(act, task, _EPISODES.value, _SEED.value, info)
  else:
    agent, config, info = rundirs.load_agent(_RUN_DIR.value, _CHECKPOINT.value)
    info = {"run_dir": str(_RUN_DIR.value), "learner": f"rlff {config.method}",
            "training_seed": config.seed, "training_steps": config.steps,
            "alpha": config.alpha, **info}
    data = experts.expert(agent, config.task, _EPISODES.value, _SEED.value, info)
  demos.save(out, data, quantized=_QUANTIZED.value)
  print(f"wrote {out}: {data.summary()} (checkpoint step {info['step']})")


if __name__ == "__main__":
  cli.run(main)
