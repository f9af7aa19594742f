"""The reference data of a run, from its config: expert demonstrations and failed experiences.

Expert demonstrations come from `config.demos.path` or, by default, the set rlff ships for the
task. Failures come from `config.failures.path` or are derived on the fly from the expert set
(`random_actions`, the paper's) or from a random policy, seeded by `config.failures.seed`.
A path is an rlff file (.npz) or a Minari dataset (`minari:<id>`, rlff/data/minari_sets.py).
Everything is validated against the task's environment before training starts.
"""

from rlff.data import demos, minari_sets
from rlff.failures import generators
from rlff.envs import make_environment



def read_set(path: str, env, task: str) -> demos.Demonstrations:
  """The set at `path`: an rlff file, or a Minari dataset by its id."""
  if minari_sets.is_minari(path):
    return minari_sets.load(path, env, task)
  return demos.load(path, env, task)


def expert_demonstrations(config, env=None) -> demos.Demonstrations:
  """`env` (any environment of the task) is what files are checked against."""
  env = env or make_environment(config.task, 0)
  if config.demos.path:
    return read_set(config.demos.path, env, config.task)
  return demos.load_shipped(config.task, env)


def failed_experiences(config, env=None) -> demos.Demonstrations:
  """`env` (any environment of the task) is what files are checked against."""
  env = env or make_environment(config.task, 0)
  f = config.failures
  if f.path:
    data = read_set(f.path, env, config.task)
    expert = None
  else:
    expert = expert_demonstrations(config, env)
    if f.generator == "random_actions":
      data = generators.random_actions(expert, f.seed)
    else:
      data = generators.random_policy(config.task, expert.num_episodes, f.seed)
  if f.margin > 0:
    expert = expert or expert_demonstrations(config, env)
    data = generators.margin_filter(data, f.margin, float(expert.episode_returns().mean()))
  return data


# A method's `reference` kind (rlff.methods.registry) -> how a run's config yields that data.
LOADERS = {"failures": failed_experiences, "demos": expert_demonstrations}


def load(kind: str, config, env=None) -> demos.Demonstrations:
  return LOADERS[kind](config, env)
