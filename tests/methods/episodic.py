"""Rollouts with short episodes and the learner's inputs on them, for the episodic methods'
tests (sil, self-imitation, ircr, rrd)."""

import numpy as np
import torch

from rlff.agent.learner import RewardInputs
from rlff.agent.rollout import Rollout
from rlff.methods import registry

OBS, ACT = 3, 1


def rollout(seed=0, t=12, b=2, every=4, terminate=False):
  """[t, b] steps; each environment's episode ends every `every` steps (a time limit, or with
  `terminate` a fall) with its return on the last step, larger for later episodes."""
  rng = np.random.default_rng(seed)
  r = Rollout.zeros(t, b, OBS, ACT)
  r.observation[...] = rng.normal(size=r.observation.shape)
  r.next_observation[...] = rng.normal(size=r.observation.shape)
  r.action[...] = rng.normal(size=r.action.shape)
  r.executed_action[...] = np.clip(r.action, -1, 1)
  ends = (np.arange(t)[:, None] % every == every - 1) & np.ones((1, b), bool)
  r.last[...] = ends
  r.reward[...] = np.where(ends, 1.0 + np.arange(t)[:, None] + np.arange(b)[None], 0.0)
  r.dense_reward[...] = r.reward
  r.discount[...] = np.where(ends & terminate, 0.0, 1.0)
  return r


def inputs(r: Rollout, value=0.0, gamma=0.9) -> RewardInputs:
  shape = r.reward.shape
  return RewardInputs(rollout=r, observation=torch.from_numpy(r.observation),
                      env_reward=r.reward.astype(np.float64), value=np.full(shape, value),
                      next_value=np.full(shape, value), normalize=lambda x: x, gamma=gamma,
                      gae_lambda=0.95)


def method_fields(name: str, **changes) -> dict:
  """The method's own fields at their defaults, with `changes`: what its part is built with."""
  return {**{k: f.default for k, f in registry.get(name).fields.items()}, **changes}
