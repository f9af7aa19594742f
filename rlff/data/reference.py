"""The reference data of a run, from its config: expert demonstrations and failed experiences.

Expert demonstrations come from `config.demos.path` or, by default, the set rlff ships for the
task. Failures come from `config.failures.path` or are derived on the fly from the expert set
(`random_actions`, the paper's) or from a random policy, seeded by `config.failures.seed`.
Everything is validated against the task's environment before training starts.
"""

from rlff.data import demos, failures
from rlff.envs import make_environment

GENERATORS = ("random_actions", "random_policy")


def expert_demonstrations(config, env=None) -> demos.Demonstrations:
  """`env` (any environment of the task) is what files are checked against."""
  env = env or make_environment(config.task, 0)
  if config.demos.path:
    return demos.load(config.demos.path, env, config.task)
  return demos.load_shipped(config.task, env)


def failed_experiences(config) -> demos.Demonstrations:
  env = make_environment(config.task, 0)
  f = config.failures
  if f.path:
    data = demos.load(f.path, env, config.task)
    expert = None
  else:
    expert = expert_demonstrations(config, env)
    if f.generator == "random_actions":
      data = failures.random_actions(expert, f.seed)
    else:
      data = failures.random_policy(config.task, expert.num_episodes, f.seed)
  if f.margin > 0:
    expert = expert or expert_demonstrations(config, env)
    data = failures.margin_filter(data, f.margin, float(expert.episode_returns().mean()))
  return data


# A method's `reference` kind (rlff.methods.registry) -> how a run's config yields that data.
LOADERS = {"failures": failed_experiences, "demos": expert_demonstrations}


def load(kind: str, config) -> demos.Demonstrations:
  return LOADERS[kind](config)
