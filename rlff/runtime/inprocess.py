"""Actors in the learner's process, run one after another: deterministic and easy to debug."""

import numpy as np

from rlff.agent.rollout import Rollout
from rlff.runtime.base import ActorPlan, Runtime, split


class InProcessRuntime(Runtime):

  def __init__(self, plan: ActorPlan):
    self.plan = plan
    self.actors = [recipe() for recipe in plan.recipes]
    self.buffer = Rollout.zeros(plan.unroll_length, plan.num_envs, plan.obs_dim,
                                plan.act_dim)

  def collect(self, variables: np.ndarray) -> Rollout:
    episodes = []
    for actor, (start, stop) in zip(self.actors, self.plan.env_ranges()):
      actor.update(variables)
      episodes += actor.unroll(self.buffer.env_slice(start, stop))
    self.buffer.episodes = episodes
    return self.buffer

  def evaluate(self, variables: np.ndarray, seeds: list[int]) -> list[dict]:
    parts = split(seeds, len(self.actors))
    return [r for actor, part in zip(self.actors, parts) if part
            for r in actor.evaluate(variables, part)]

  def save(self) -> list:
    return [actor.save() for actor in self.actors]

  def restore(self, states: list) -> None:
    for actor, state in zip(self.actors, states, strict=True):
      actor.restore(state)
