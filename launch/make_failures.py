r"""Make a set of failed experiences (see rlff/failures/generators.py for the generators).

  # The paper's: expert states, uniform random actions.
  python launch/make_failures.py --kind=random_actions --demos=rlff/data/demos/walker-walk.npz \
      --out=failures/walker-random_actions.npz
  python launch/make_failures.py --kind=random_policy --task=walker-walk --episodes=10 --out=...
  python launch/make_failures.py --kind=noisy_expert --run_dir=RUN --sigma=0.5 --out=...
  python launch/make_failures.py --kind=checkpoint --run_dir=RUN --checkpoint=PATH --out=...
  # Any of them keeping only episodes below 0.5 x the expert's mean return:
  ... --margin=0.5 --expert_demos=rlff/data/demos/walker-walk.npz
"""

import _bootstrap  # noqa: F401  (puts the checkout on sys.path first)

from absl import flags

from rlff.data import demos
from rlff.failures import generators
from rlff.training import cli, rundirs
from rlff.envs import check_task, make_environment

_KIND = flags.DEFINE_enum("kind", None, generators.KINDS, "Failure generator.", required=True)
_OUT = flags.DEFINE_string("out", None, "Output .npz file.", required=True)
_DEMOS = flags.DEFINE_string("demos", None, "Expert demonstrations (random_actions).")
_TASK = flags.DEFINE_string("task", None, "Task (random_policy).")
_RUN_DIR = flags.DEFINE_string("run_dir", None, "Run directory (noisy_expert, checkpoint).")
_CHECKPOINT = flags.DEFINE_string("checkpoint", "best", "best, latest or a checkpoint path.")
_SIGMA = flags.DEFINE_float("sigma", 0.5, "Action noise scale (noisy_expert).")
_EPISODES = flags.DEFINE_integer("episodes", 10, "Episodes to roll out.", lower_bound=1)
_SEED = flags.DEFINE_integer("seed", 0, "Seed of the generator.", lower_bound=0)
_MARGIN = flags.DEFINE_float("margin", None, "Keep episodes below margin x expert return.")
_EXPERT = flags.DEFINE_string("expert_demos", None, "Expert file whose mean return --margin uses.")
_FORCE = flags.DEFINE_bool("force", False, "Replace --out if it exists.")


def _need(flag, name):
  if flag.value is None:
    cli.fail(f"--kind={_KIND.value} needs --{name}")
  return flag.value


def main(argv):
  del argv
  out = cli.output_path(_OUT.value, _FORCE.value)
  kind = _KIND.value
  if kind == "random_actions":
    expert = demos.load(_need(_DEMOS, "demos"))
    data = generators.random_actions(expert, _SEED.value)
  elif kind == "random_policy":
    task = _need(_TASK, "task")
    check_task(task)
    data = generators.random_policy(task, _EPISODES.value, _SEED.value)
  else:
    agent, config, info = rundirs.load_agent(_need(_RUN_DIR, "run_dir"), _CHECKPOINT.value)
    info = {"run_dir": _RUN_DIR.value, **info}
    if kind == "noisy_expert":
      data = generators.noisy_expert(agent, config.task, _SIGMA.value, _EPISODES.value,
                                   _SEED.value, info)
    else:
      data = generators.early_checkpoint(agent, config.task, _EPISODES.value, _SEED.value, info)
  task = data.task
  if _MARGIN.value is not None:
    expert = demos.load(_need(_EXPERT, "expert_demos"), make_environment(task, 0), task)
    total = data.num_episodes
    data = generators.margin_filter(data, _MARGIN.value, float(expert.episode_returns().mean()))
    print(f"margin {_MARGIN.value}: kept {data.num_episodes} of {total} episodes")
  demos.save(out, data)
  print(f"wrote {out}: {kind} failures, {data.summary()}")


if __name__ == "__main__":
  cli.run(main)
