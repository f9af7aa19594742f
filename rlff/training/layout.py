"""How a run uses the machine's cores when the config leaves it open (`runtime.layout=auto`).

A synchronous PPO iteration is collection (the actors step) then the update (the learner runs
its epochs while the actors wait). The rule below picks from what was measured on 2 cores
(docs/performance.md gives the figures and the commands that measure them), not from this host:

- Actors: one process per core, up to one per environment. An actor's batch steps more
  environments per second per core the more it holds, but never so much more that fewer actors
  on idle cores win. With `runtime.policy_lag=1` the learner updates while they collect, so one
  core is left to it. One core: the actor runs in the learner's process (no process to talk
  to). On Ray the count is this machine's cores too: a cluster's size is the researcher's to set.
- The learner's threads: one. A second thread makes the small update somewhat faster on an
  idle machine, but torch's OpenMP threads spin at every barrier: with one core taken by any
  other process (a second run, a sweep's neighbour) the same update is many times slower, and
  OpenMP's passive waiting loses less but gains little. A research machine is shared, so the
  rule does not take that bet.
- The update: compiled (`runtime.compiled_update`, rlff/agent/compiled_step.py) wherever a C++
  compiler is found: the same math in fewer, fused kernels (`launch/bench.py --update_options`
  measures it); on held-out seeds it learns what the eager step learns (RESULTS, "The
  minibatch step compiled whole"). It costs seconds of compilation at a run's start, the first
  time on a machine the most (torch keeps its kernels on disk).

`runtime.policy_lag` is never chosen: it changes what PPO computes (its ratio is taken against
a policy one update old), and its learning check found it below the synchronous run on one
setting of six (RESULTS, "Collecting during the update"), so it stays the researcher's choice.
Ray is never chosen either.

Whatever is chosen lands in the run's config.json; a resumed run takes it from there, so it
continues with the layout it started with on any machine.
"""

import os
import shutil

LAYOUTS = ("auto", "fixed")  # fixed: the defaults before `auto` (2 actor processes at most,
                             # one learner thread), for comparing against them.
FIELDS = ("kind", "num_actors", "learner_threads", "compiled_update")  # What a layout decides.


def cores() -> int:
  """The cores this process may run on (a container's or taskset's share, not the host's)."""
  try:
    return len(os.sched_getaffinity(0))
  except AttributeError:  # Not Linux.
    return os.cpu_count() or 1


def has_compiler() -> bool:
  """Whether torch.compile can build kernels here: inductor's CPU backend calls a C++ compiler."""
  return any(shutil.which(name) for name in ("g++", "c++", "clang++"))


def choose(config, available: int, recorded: dict | None = None) -> str:
  """Fills each of the config's unset `runtime` FIELDS in place and returns why, in one line.

  `recorded`: the `runtime` group of the run being resumed; its values are taken for every
  field left unset, so a resumed run keeps its layout.
  """
  r = config.runtime
  unset = [name for name in FIELDS if r[name] is None]
  if not unset:
    return "runtime.kind, num_actors, learner_threads and compiled_update as set"
  if recorded is not None and all(recorded.get(name) is not None for name in unset):
    for name in unset:
      r[name] = recorded[name]
    return (f"{', '.join(f'runtime.{name}={r[name]}' for name in unset)} as the run recorded "
            "them when it started")
  if r.layout == "fixed":
    fixed = {"kind": "processes", "num_actors": min(2, available), "learner_threads": 1,
             "compiled_update": False}
    for name in unset:
      r[name] = fixed[name]
    return f"runtime.layout=fixed: {_describe(config)}"
  lag = r.policy_lag == 1
  if r.kind is None:
    r.kind = "processes" if available >= 2 else "inprocess"
  if r.num_actors is None:
    r.num_actors = 1 if r.kind == "inprocess" else max(1, min(available - lag,
                                                               config.ppo.num_envs))
  if r.learner_threads is None:
    r.learner_threads = 1  # More spin at barriers when another process holds a core (above).
  why = ("the learner updates while the actors collect (policy_lag=1), so they leave it a core"
         if lag else "one actor per core; the learner on one thread")
  if r.compiled_update is None:
    r.compiled_update = has_compiler()
    why += ("; a C++ compiler is here, so its update is compiled" if r.compiled_update else
            "; no C++ compiler, so its update runs eagerly")
  return f"runtime.layout=auto on {available} core(s): {_describe(config)} ({why})"


def _describe(config) -> str:
  r = config.runtime
  envs = config.ppo.num_envs
  where = "in the learner's process" if r.kind == "inprocess" else f"as {r.kind}"
  return (f"{r.num_actors} actor(s) {where}, {envs // r.num_actors}"
          f"{'+' if envs % r.num_actors else ''} environments each, the learner on "
          f"{r.learner_threads} thread(s), {'compiled' if r.compiled_update else 'eager'} update")
