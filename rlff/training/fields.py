"""The run's own groups, each knob declared once (rlff.fields.Field): where actors live and how
a run uses the machine (runtime), evaluation, checkpoints, Gymnasium's tasks and the expert
demonstrations. The base config's groups, their checks and what an older run's stored config
reads as (`before`) come from here; what ties fields together (the actors a batch can be split
over, a compiler for a compiled update) is checked in config.py."""

from rlff.fields import Field

KINDS = ("inprocess", "processes", "ray")  # rlff.runtime.KINDS (a test holds them equal).
LAYOUTS = ("auto", "fixed")                # layout.LAYOUTS.

# The run's own top-level fields: what to run. Their checks name the registries they read
# (config.py's _check_top); declared here for their defaults and what an older config reads as.
RUN = {
    "task": Field("walker-walk", "dm_control suite task (`domain-task`) or Gymnasium MuJoCo id "
                  "(`Walker2d-v5`; configs/gym/)."),
    "method": Field("rlff", "The paper's; any name in rlff/methods/registry.py's METHODS (the "
                    "README's methods table is made from it)."),
    "variant": Field("", "The registered variant (registry.VARIANTS) the config string named "
                     "with method=<variant>, \"\" = none: it names the run's directory, so a "
                     "variant and its method never share one."),
    "seed": Field(0, "Seeds networks, environments, sampling and minibatch order.", low=0,
                  integer=True),
    "steps": Field(1_000_000, "Total environment steps (rounded up to whole iterations).", low=1,
                   integer=True),
    "alpha": Field(1, "Sparsity: the reward arrives every alpha steps (1 = dense).", low=1,
                   integer=True),
    "sparse_mode": Field("accumulate", "accumulate (window sums, sparse return == dense) or "
                         "sample.", choices=("accumulate", "sample")),
}

GYM = {
    "terminate_when_unhealthy": Field(True, "Gymnasium tasks that end when the robot falls "
                                      "(Hopper, Walker2d, Humanoid, ...): false = never (a "
                                      "control). Training only; evaluation keeps the standard "
                                      "task."),
}

DEMOS = {
    "path": Field("", "Expert demonstrations (.npz) of pofd and gail (rlff derives its failures "
                  "from them); \"\" = the set rlff ships for the task."),
}

RUNTIME = {
    "layout": Field("auto", "auto: kind, num_actors, learner_threads, compiled_update left "
                    "unset are chosen at start for this machine by a measured rule "
                    "(rlff/training/layout.py), logged and recorded in config.json; fixed: the "
                    "defaults before auto (processes, 2 actors at most, one learner thread). A "
                    "resumed run keeps what it recorded.", choices=LAYOUTS, before="fixed"),
    "kind": Field(None, "inprocess | processes | ray (auto: processes with 2+ cores, else "
                  "inprocess).", choices=KINDS, unset=str),
    "num_actors": Field(None, "Actors; envs split between them (auto: one per core, one core "
                        "left with policy_lag=1).", low=1, integer=True, unset=int),
    "learner_threads": Field(None, "Torch's and numpy's BLAS threads for the learner (auto: "
                             "one; more spin at every barrier, and with another process on a "
                             "core the update is much slower: layout.py).", low=1, integer=True,
                             unset=int),
    "compiled_update": Field(None, "PPO's minibatch step compiled into one graph "
                             "(rlff/agent/compiled_step.py): the same math, last bits differ "
                             "from eager and between processors; needs a C++ compiler (auto: "
                             "layout.py's rule).", unset=bool, before=False),
    "max_restarts": Field(3, "Dead actors restarted per run (processes, ray); then stop.", low=0,
                          integer=True),
    "actor_timeout_s": Field(0.0, "An actor with no answer this long is hung: ended (SIGKILL, "
                             "ray.kill) and restarted as a dead one is. 0 = measured: 10x the "
                             "longest answer so far, at least 60 s (rlff.runtime.base.Patience).",
                             low=0, hint="(0 = measured)"),
    "policy_lag": Field(0, "1: the actors collect the next rollout with the parameters before "
                        "each update while the learner updates (an asynchronous learner: both "
                        "cores busy; PPO's ratio is then taken against a policy one update "
                        "old). Changes what is learned; the same samples on every runtime. On "
                        "two cores num_actors=1 leaves the learner a core "
                        "(docs/performance.md).", choices=(0, 1),
                        hint="(0: synchronous, 1: collect during the update)"),
    "address": Field("", "ray: cluster to join (\"auto\", \"ray://host:10001\"); \"\" starts a "
                     "local Ray instance."),
    "connect_timeout_s": Field(30.0, "ray: how long joining runtime.address may take before the "
                               "run stops in one line (nothing answering there: at once once "
                               "this passes); a local instance gets twice this.", low=0,
                               low_open=True),
}

EVAL = {
    "every_steps": Field(50_000, "Deterministic evaluation on the dense reward (0 = end only), "
                         "on the actors between iterations, episodes split among them, this far "
                         "apart over the last final_evaluations evaluations.", low=0,
                         integer=True, hint="(0 = only at the end)"),
    "early_every_steps": Field(100_000, "Apart before that stretch (0 = every_steps "
                               "throughout): the curve's shape needs fewer, and each costs ~10k "
                               "steps.", low=0, integer=True,
                               hint="(0 = every eval.every_steps throughout)"),
    "episodes": Field(10, "Episodes per evaluation, one per fixed evaluation seed.", low=1,
                      integer=True),
    "final_evaluations": Field(5, "A run's final return: the mean of its last this many "
                               "evaluations (one 10-episode evaluation swings by +-150).", low=1,
                               integer=True),
    "task": Field("", "Evaluate on this task instead (\"\" = the training task): a dense twin "
                  "judged on its sparse task (train cartpole-swingup, judge "
                  "cartpole-swingup_sparse). Same observation and action sizes."),
}

CHECKPOINT = {
    "every_steps": Field(100_000, "Also written at the end and on Ctrl-C / SIGTERM.", low=0,
                         integer=True),
    "keep": Field(2, "Newest checkpoints kept on disk.", low=1, integer=True),
}


def _groups() -> dict:
  from rlff.agent.fields import NETWORK, PPO
  from rlff.failures.fields import FAILURES
  from rlff.methods.fields import DISCRIMINATOR, SHAPING
  return {"gym": GYM, "demos": DEMOS, "failures": FAILURES, "shaping": SHAPING,
          "discriminator": DISCRIMINATOR, "ppo": PPO, "network": NETWORK, "runtime": RUNTIME,
          "eval": EVAL, "checkpoint": CHECKPOINT}


# Every group of the config, in the order the base config lays them out (the top-level fields
# are RUN's). SHAPING is the registry's own dict, so a method registered
# later brings its fields here too.
GROUPS = _groups()
