"""Where actors live. A runtime ships a flat parameter vector to its actors and returns one
Rollout of all their environments; it knows nothing of PPO or of any method.

  inprocess  actors in the learner's process: tests, debugging, bit-for-bit reproducible.
  processes  one worker process per actor, sharing memory with the learner (the default).
  ray        one Ray actor per actor, on this machine or a cluster (`pip install -e .[ray]`).

The worker runtimes restart an actor that dies, from its state at the start of the iteration,
up to `max_restarts` times per run (rlff.runtime.base.RestartBudget).
"""

from rlff.runtime.base import ActorFailure, ActorPlan, RestartBudget, Runtime, WorkerRuntime
from rlff.runtime.inprocess import InProcessRuntime
from rlff.runtime.processes import ProcessRuntime

KINDS = ("inprocess", "processes", "ray")


def make_runtime(kind: str, plan: ActorPlan, max_restarts: int = 0, address: str = "",
                 actor_timeout_s: float = 0.0, connect_timeout_s: float = 30.0) -> Runtime:
  if kind == "inprocess":
    return InProcessRuntime(plan)
  if kind == "processes":
    return ProcessRuntime(plan, max_restarts=max_restarts, actor_timeout_s=actor_timeout_s)
  if kind == "ray":
    from rlff.runtime.ray_runtime import RayRuntime
    return RayRuntime(plan, max_restarts=max_restarts, address=address,
                      actor_timeout_s=actor_timeout_s, connect_timeout_s=connect_timeout_s)
  raise ValueError(f"unknown runtime {kind!r}; expected one of {', '.join(KINDS)}")


__all__ = ["ActorFailure", "ActorPlan", "InProcessRuntime", "KINDS", "ProcessRuntime",
           "RestartBudget", "Runtime", "WorkerRuntime", "make_runtime"]
