"""An actor: a batch of environments and a copy of the policy, returning fixed-length rollouts.

It knows nothing of PPO or of any method: it samples a ~ N(mu(s), sigma), records log pi(a|s),
steps its environments with the sample clipped to the action bounds, and stores both: the raw
sample (`action`, for PPO's log-probabilities) and the executed one (`executed_action`, what a
discriminator compares with reference data, whose actions all lie within the bounds)
and resets finished episodes. Its whole state (environments mid-episode, RNG) can be saved, so a
resumed run continues exactly. Between iterations it can also evaluate a policy on dense-reward
episodes of its own, so evaluation runs on the actors' cores, split among them.
"""

import json
import math
from collections.abc import Callable

import numpy as np

from rlff.agent.episodes import run_batch_episodes
from rlff.agent.networks import Agent
from rlff.agent.rollout import Rollout
from rlff.envs import EnvironmentBatch

_NOISE_STREAM = 1  # Keeps action noise independent of the environment's own seed use.


class Actor:
  """Steps a batch of environments (rlff.envs.EnvironmentBatch) in lockstep with one batched
  policy evaluation per step."""

  def __init__(self, envs: EnvironmentBatch, agent: Agent, noise_seeds: list[int],
               make_eval_batch: Callable[[list[int]], EnvironmentBatch] | None = None):
    self.envs = envs
    self.policy = agent.numpy_policy()
    self._eval_policy = agent.numpy_policy()
    self._make_eval_batch, self._eval_batches = make_eval_batch, {}
    # One noise stream per environment: what an environment sees does not depend on which
    # actor steps it, so runtimes and actor counts agree sample for sample (to float
    # rounding across actor counts: the batched policy's arithmetic depends on the batch).
    self.rngs = [np.random.default_rng([seed, _NOISE_STREAM]) for seed in noise_seeds]
    spec = envs.action_spec()
    self._low, self._high = spec.minimum.astype(np.float32), spec.maximum.astype(np.float32)
    self._obs = envs.reset()
    n = len(envs)
    self._dense_return, self._sparse_return = np.zeros(n), np.zeros(n)
    self._forward_return = np.zeros(n)  # NaN on a task with no forward term.
    self._length = np.zeros(n, np.int64)
    self.update(agent.policy_variables())

  def update(self, variables: np.ndarray) -> None:
    self.policy.load(variables)
    log_std = self.policy.log_std.astype(np.float64)
    self._std = np.exp(log_std).astype(np.float32)
    self._log_prob_offset = float(log_std.sum() + 0.5 * log_std.size * math.log(2 * math.pi))

  def unroll(self, out: Rollout) -> list[dict]:
    """Fills `out` (shape [T, len(envs)]) in place and returns the episodes that ended."""
    episodes = []
    length = out.reward.shape[0]
    # Each environment's noise for the whole unroll in one draw from its own stream.
    noises = np.stack([rng.standard_normal((length, self._std.size), dtype=np.float32)
                       for rng in self.rngs], axis=1)
    fixed_std = not self.policy.state_dependent_std
    if fixed_std:  # What does not depend on the states, for the whole unroll at once.
      scaled_noises = self._std * noises
      out.log_prob[:] = -0.5 * np.square(noises).sum(-1) - self._log_prob_offset
    for t in range(length):
      obs = self._obs
      if fixed_std:
        action = np.add(self.policy.mean(obs), scaled_noises[t], out=out.action[t])
      else:
        mean, log_std = self.policy.mean_log_std(obs)
        action = mean + np.exp(log_std) * noises[t]
        offset = log_std.sum(-1) + 0.5 * log_std.shape[-1] * math.log(2 * math.pi)
        out.action[t] = action
        out.log_prob[t] = -0.5 * np.square(noises[t]).sum(-1) - offset
      out.observation[t] = obs
      executed = out.executed_action[t]
      np.minimum(np.maximum(action, self._low, out=executed), self._high, out=executed)  # np.clip
      step = self.envs.step(executed)
      out.next_observation[t] = step.next_observation
      out.reward[t], out.dense_reward[t] = step.reward, step.dense_reward
      out.discount[t], out.last[t] = step.discount, step.last
      self._dense_return += step.dense_reward  # float64 sums, as the environments gave them.
      self._sparse_return += step.reward
      self._forward_return += step.forward_reward
      self._length += 1
      for i in np.flatnonzero(step.last):
        episodes.append({"dense_return": float(self._dense_return[i]),
                         "sparse_return": float(self._sparse_return[i]),
                         "forward_return": float(self._forward_return[i]),
                         "length": int(self._length[i])})
        self._dense_return[i] = self._sparse_return[i] = self._length[i] = 0
        self._forward_return[i] = 0
      self._obs = step.observation
    return episodes

  def evaluate(self, variables: np.ndarray, seeds: list[int]) -> list[dict]:
    """One deterministic episode (the policy mean) per seed, {"return", "forward"} (its summed
    forward reward term, None on a task with none), in lockstep on an
    environment batch (the batched physics where the task has one). Each seed's environment is
    built once and reseeded before every evaluation, so every evaluation starts from the same
    states; they are not part of the actor's state."""
    if not seeds:
      return []
    if self._make_eval_batch is None:
      raise RuntimeError("this actor was built without evaluation environments")
    key = tuple(seeds)
    if key not in self._eval_batches:
      self._eval_batches[key] = self._make_eval_batch(list(seeds))
    batch = self._eval_batches[key]
    for env, seed in zip(batch.envs, seeds):
      env.reseed(seed)
    self._eval_policy.load(variables)
    returns, forward = run_batch_episodes(batch, self._eval_policy.mean, with_forward=True)
    return [{"return": float(r), "forward": None if math.isnan(f) else float(f)}
            for r, f in zip(returns, forward)]

  def save(self) -> dict:
    return {"envs": self.envs.save(), "obs": self._obs.copy(),
            "dense_return": self._dense_return.copy(), "sparse_return": self._sparse_return.copy(),
            "length": self._length.copy(), "forward_return": self._forward_return.copy(),
            "rngs": [json.dumps(rng.bit_generator.state) for rng in self.rngs]}

  def restore(self, state: dict) -> None:
    self.envs.restore(list(state["envs"]))
    self._obs = np.array(state["obs"], np.float32)
    self._dense_return = np.array(state["dense_return"], np.float64)
    self._sparse_return = np.array(state["sparse_return"], np.float64)
    self._length = np.array(state["length"], np.int64)
    # Checkpoints before 2026-12-24 lack it: the running episodes' forward sums restart at 0.
    self._forward_return = np.array(state.get("forward_return", np.zeros(len(self._length))),
                                    np.float64)
    for rng, rng_state in zip(self.rngs, state["rngs"], strict=True):
      rng.bit_generator.state = json.loads(rng_state)


def regroup_states(states: list[dict], envs_per_actor) -> list[dict]:
  """Actor states re-split for another number of actors. Every field of a state is per
  environment (a list, or an array over environments), so states concatenate and split."""
  merged = {}
  for key in states[0]:
    parts = [state[key] for state in states]
    merged[key] = (sum((list(p) for p in parts), []) if isinstance(parts[0], list)
                   else np.concatenate([np.asarray(p) for p in parts]))
  total = len(merged["envs"])
  if total != sum(envs_per_actor):
    raise ValueError(f"states of {total} environments for a layout of {sum(envs_per_actor)}")
  out, start = [], 0
  for size in envs_per_actor:
    out.append({key: value[start:start + size] for key, value in merged.items()})
    start += size
  return out


def build_actor(make_batch: Callable[[list[int]], EnvironmentBatch],
                make_agent: Callable[[], Agent], env_seeds: list[int],
                make_eval_batch: Callable[[list[int]], EnvironmentBatch] | None = None) -> Actor:
  """Picklable recipe target: runtimes call this where the actor is to live. `make_batch` and
  `make_eval_batch` build one batch of environments from their seeds (rlff.envs.make_batch
  with the run's task and sparsity, and with the task it is judged on, dense)."""
  return Actor(make_batch(list(env_seeds)), make_agent(), env_seeds, make_eval_batch)
