"""Where actors live. A runtime ships a flat parameter vector to its actors and returns one
Rollout of all their environments; it knows nothing of PPO or of any method.

  inprocess  actors in the learner's process: tests, debugging, bit-for-bit reproducible.
  processes  one worker process per actor, sharing memory with the learner (the default).
"""

from rlff.runtime.base import ActorLayout, Runtime
from rlff.runtime.inprocess import InProcessRuntime
from rlff.runtime.processes import ProcessRuntime

KINDS = ("inprocess", "processes")


def make_runtime(kind: str, layout: ActorLayout) -> Runtime:
  if kind == "inprocess":
    return InProcessRuntime(layout)
  if kind == "processes":
    return ProcessRuntime(layout)
  raise ValueError(f"unknown runtime {kind!r}; expected one of {', '.join(KINDS)}")


__all__ = ["ActorLayout", "InProcessRuntime", "KINDS", "ProcessRuntime", "Runtime",
           "make_runtime"]
