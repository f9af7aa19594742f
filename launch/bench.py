"""Throughput figures for one task, one JSON object per line (compare ratios from one run).

  python launch/bench.py --task=walker-walk
  python launch/bench.py --env_only --task=walker-walk,cheetah-run,Hopper-v5   # stepping only
  python launch/bench.py --update_only --task=Humanoid-v5                      # the update alone
  python launch/bench.py --methods=all --task=cheetah-run --set=alpha=1000      # each method's cost
  python launch/bench.py --from_runs=runs/episodic_tuning          # the same, from a sweep's runs

Each figure is described in the module that measures it (launch/benchmarks/): stepping
(raw_mj_step, env_step, env_step_allcores, rlff_env_step, batch, batch_allcores), training
(actor_1proc, actor_allcores, train, train_against, train_policy_lag, ray), update
(update_step, update_cost, update_option, update_against), methods (method_cost,
method_cost_recorded) and peers (peer_envpool, peer_sb3_train).

`cpu_steal` (on raw_mj_step: over all the collection figures; on train: over training) is the
share of CPU time the hypervisor gave to other guests. On a shared host, figures measured while
it is well above 0 are not comparable with quiet ones.
"""

import _bootstrap  # noqa: F401  (puts the checkout on sys.path first)

import functools

import numpy as np
import threadpoolctl
import torch
from absl import flags

from benchmarks import methods, peers, report, stepping, training, update
from configs.base import get_base_config
from rlff.analysis import plotting
from rlff.errors import UserError
from rlff.training import cli
from rlff.training.config import resolve, validate

_TASK = flags.DEFINE_list("task", ["walker-walk"], "Tasks (suite `domain-task` or Gymnasium "
                          "ids); all but --env_only figures use the first.")
_ENV_ONLY = flags.DEFINE_bool("env_only", False, "Only the stepping figures (raw_mj_step, "
                              "env_step, rlff_env_step, batch, batch_allcores), for each task.")
_METHODS = flags.DEFINE_list("methods", None, "Only each method's cost beside PPO's, in one "
                             "run (`method_cost`): these methods and variants, or all.")
_METHOD = flags.DEFINE_string("method", "ppo", "Method for `train` (ppo: the PPO core alone; the "
                              "discriminator methods need the task's shipped demonstrations).")
_SECONDS = flags.DEFINE_float("seconds", 5.0, "Approximate duration of each measurement.")
_TRAIN_STEPS = flags.DEFINE_integer("train_steps", 200_000, "Environment steps for `train`.")
_LEARNER_THREADS = flags.DEFINE_integer("learner_threads", None,
                                        "runtime.learner_threads for `train` (default: config's).")
_RAY = flags.DEFINE_bool("ray", False, "Also compare the Ray runtime with the process runtime.")
_ONLY_RAY = flags.DEFINE_bool("only_ray", False, "Only the Ray comparison.")
_OVERLAP = flags.DEFINE_bool("overlap", False, "Also train with collection overlapping the "
                             "update (`train_policy_lag`: runtime.policy_lag=1).")
LAG = {"runtime.policy_lag": 1}
_TRAIN_AGAINST = flags.DEFINE_multi_string(
    "train_against", [], "key=value config setting (repeatable) for a second `train` figure "
    "in the same run, e.g. --train_against=ppo.epochs=10 --train_against=ppo.learning_rate=1e-3.")
_SET = flags.DEFINE_multi_string(
    "set", [], "key=value config setting (repeatable) for every configuration this run "
    "measures, e.g. --set=runtime.compiled_update=false to time the eager update's layout.")
_PEERS = flags.DEFINE_bool("peers", False, "Also time EnvPool and Stable-Baselines3 where they "
                           "are installed (`peer_envpool`, `peer_sb3_train`).")
_PEER_TRAIN_STEPS = flags.DEFINE_integer("peer_train_steps", 20_480,
                                         "Environment steps for `peer_sb3_train`.")
_UPDATE_ONLY = flags.DEFINE_bool("update_only", False, "Only the PPO update's cost by minibatch "
                                 "size (`update_step`, `update_cost`).")
_UPDATE_OPTIONS = flags.DEFINE_bool(
    "update_options", False, "Only the whole PPO update under each speed option torch offers "
    "publicly, alternating (`update_option`; needs a C++ compiler for torch.compile).")
_FROM_RUNS = flags.DEFINE_list("from_runs", None, "Only each method's cost read from the "
                                "records of finished runs under these directories (a sweep's "
                                "root): `method_cost_recorded`, by task and arm.")
_REPEATS = flags.DEFINE_integer("repeats", 3, "Alternating repeats of the collection figures, "
                                "or rounds of every method with --methods; the median of each "
                                "is reported.")


@functools.cache
def _set_settings() -> dict:
  """--set's settings, parsed once for every configuration they apply to."""
  return report.settings(_SET.value)


def _config(task: str, num_actors: int | None = None, num_envs: int | None = None):
  """The base config for `task` with --set applied (and one actor's share of the environments,
  where given), resolved for this machine: the layout training's default picks here."""
  config = get_base_config()
  config.task = task
  report.apply(config, _set_settings(), "--set")
  if num_actors is not None:
    config.runtime.num_actors, config.ppo.num_envs = num_actors, num_envs
  return resolve(config)


def _train_config(task: str, settings: dict):
  config = get_base_config()
  config.task, config.steps = task, _TRAIN_STEPS.value
  config.method = _METHOD.value
  if _LEARNER_THREADS.value is not None:
    config.runtime.learner_threads = _LEARNER_THREADS.value
  config.eval.every_steps = 0
  config.checkpoint.every_steps = 0
  report.apply(config, _set_settings(), "--set")
  report.apply(config, settings, "--train_against")
  return validate(config)


def _update_figures(base, train_config, against, against_config) -> None:
  if _UPDATE_OPTIONS.value:
    update.emit_options(base.task, update.options(train_config, max(7, _REPEATS.value)))
    return
  update.emit_steps(train_config, update.step_seconds(train_config, _REPEATS.value))
  if against_config is not None:
    seconds, seconds_against = update.against([train_config, against_config],
                                              max(5, _REPEATS.value))
    report.emit(name="update_against", task=base.task, update_seconds=round(seconds, 5),
                against_update_seconds=round(seconds_against, 5),
                update_ratio=round(seconds / seconds_against, 3), settings=against)


def main(argv):
  del argv
  torch.set_num_threads(1)
  # numpy's BLAS on one thread too, as training sets it (runtime.learner_threads): its idle
  # threads spin on the other core, where an actor runs.
  threadpoolctl.threadpool_limits(1, user_api="blas")
  if _FROM_RUNS.value:
    methods.recorded_costs(plotting.find_runs(_FROM_RUNS.value))
    return
  if _METHODS.value:
    try:
      methods.names(_METHODS.value)
    except ValueError as e:
      raise UserError(f"--methods: {e}") from None
    methods.method_costs(lambda fields: _train_config(_TASK.value[0], fields), _METHODS.value,
                         _REPEATS.value)
    return
  base = _config(_TASK.value[0])
  one = _config(base.task, 1, base.ppo.num_envs // base.runtime.num_actors)
  train_config = _train_config(base.task, {})
  against = report.settings(_TRAIN_AGAINST.value)  # Checked before anything is measured.
  against_config = _train_config(base.task, against) if against else None
  if _RAY.value or _ONLY_RAY.value:
    training.ray(base, _SECONDS.value, _REPEATS.value)
    if _ONLY_RAY.value:
      return
  if _UPDATE_OPTIONS.value or _UPDATE_ONLY.value:
    _update_figures(base, train_config, against, against_config)
    return
  per_actor = base.ppo.num_envs // base.runtime.num_actors
  with stepping.AllCores() as pool:
    for task in _TASK.value if _ENV_ONLY.value else [base.task]:
      before = report.cpu_times()
      figures = stepping.stepping(task, _SECONDS.value, _REPEATS.value, per_actor, pool)
      if not _ENV_ONLY.value:  # The actors' figures share the steal reading.
        single, every = [], []
        for _ in range(_REPEATS.value):
          single.append(training.actors(one, _SECONDS.value, "inprocess"))
          every.append(training.actors(base, _SECONDS.value, "processes"))
      stepping.emit_stepping(task, figures, per_actor, report.steal_since(before))
      if _PEERS.value:
        peers.emit_envpool(task, figures, per_actor, _SECONDS.value)
  if _ENV_ONLY.value:
    return
  bare = figures["env_step"]
  training.emit_actors(one, base, float(np.median(single)), float(np.median(every)), figures)
  learner_seconds = training.train_figure("train", train_config, bare)
  if _OVERLAP.value:
    training.train_figure("train_policy_lag", _train_config(base.task, LAG), bare, LAG,
                          learner_seconds)
  if against_config is not None:
    training.train_figure("train_against", against_config, bare, against, learner_seconds)
  if _PEERS.value:
    peers.emit_sb3(train_config, bare, _PEER_TRAIN_STEPS.value)


if __name__ == "__main__":
  cli.run(main)
