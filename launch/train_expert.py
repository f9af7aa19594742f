"""Train an expert with Stable-Baselines3's SAC (an optional extra: pip install -e '.[experts]').

  python launch/train_expert.py --task=hopper-hop --steps=1000000 --run_dir=runs/experts/hopper-hop

Resumable: the same command continues a stopped job from its last chunk (model, replay buffer
and curve are saved after each). `--hours=4` caps the training time over all the jobs that
continued it. Then record its demonstrations:

  python launch/collect_demos.py --run_dir=runs/experts/hopper-hop --episodes=10 --out=...
"""

import _bootstrap  # noqa: F401  (puts the checkout on sys.path first)

from absl import flags

from rlff.data import sac_experts
from rlff.envs import check_task
from rlff.training import cli

_TASK = flags.DEFINE_string("task", None, "Task (walker-walk, Humanoid-v5, ...).", required=True)
_STEPS = flags.DEFINE_integer("steps", 1_000_000, "Environment steps in all.", lower_bound=1)
_SEED = flags.DEFINE_integer("seed", 0, "Seeds the networks and the environment.", lower_bound=0)
_RUN_DIR = flags.DEFINE_string("run_dir", None, "Where the expert lives.", required=True)
_CHUNK = flags.DEFINE_integer("chunk", 25_000, "Steps between evaluations and saves.",
                              lower_bound=1)
_EVAL_EPISODES = flags.DEFINE_integer("eval_episodes", 10, "Episodes per evaluation.",
                                      lower_bound=1)
_HOURS = flags.DEFINE_float("hours", None, "Stop once the curve's wall clock (all the jobs that "
                            "continued it) reaches this many hours; unset: no limit.",
                            lower_bound=0.0)


def main(argv):
  del argv
  check_task(_TASK.value)
  best = sac_experts.train(_TASK.value, _RUN_DIR.value, _STEPS.value, _SEED.value, _CHUNK.value,
                           _EVAL_EPISODES.value, hours=_HOURS.value)
  print(f"{_TASK.value}: {best['steps']} steps, best evaluation {best['best_eval']:.1f}")


if __name__ == "__main__":
  cli.run(main)
