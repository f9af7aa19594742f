"""Rollouts of a policy into demonstration sets: expert demonstrations, and the rollouts that
failure generators are made of (a random policy, a noisy expert, an early checkpoint).

Each episode has its own seed (its start state and any action noise), so a set is reproducible
from its metadata: `episode_seeds`, and `source` saying what made it.
"""

from collections.abc import Callable

import numpy as np

from rlff.agent.episodes import run_episodes
from rlff.data.demos import Demonstrations, environment_metadata
from rlff.envs import make_environment

SEED_OFFSET = 2_000_003  # Rollout seeds never coincide with training or evaluation seeds.

# act(observation [obs_dim], rng, (low, high)) -> action [act_dim]; clipped to the bounds after.
Act = Callable[[np.ndarray, np.random.Generator, tuple], np.ndarray]


def episode_seeds(seed: int, episodes: int) -> list[int]:
  return [SEED_OFFSET + seed * 1000 + i for i in range(episodes)]


def rollout(task: str, act: Act, seeds: list[int], source: dict) -> Demonstrations:
  """One dense-reward episode per seed, recorded step by step."""
  observations, actions, rewards, starts = [], [], [], []

  def record(i, observation, action, timestep):
    del i
    observations.append(observation)
    actions.append(action)
    rewards.append(timestep.reward)

  env = None
  for seed in seeds:
    env = make_environment(task, seed)
    rng = np.random.default_rng([seed, 7])
    spec = env.action_spec()
    bounds = (spec.minimum.astype(np.float32), spec.maximum.astype(np.float32))
    starts.append(len(rewards))
    run_episodes([env], lambda obs, rng=rng, bounds=bounds: act(obs[0], rng, bounds)[None],
                 on_step=record)
  metadata = dict(environment_metadata(env, task), source=source, episode_seeds=list(seeds))
  return Demonstrations(np.array(observations, np.float32), np.array(actions, np.float32),
                        np.array(rewards, np.float32), np.array(starts, np.int64), metadata)


def policy_actor(agent, sigma: float = 0.0) -> Act:
  """The agent's mean action (with its normalizer), plus N(0, sigma^2) noise if sigma > 0."""
  policy = agent.numpy_policy()
  policy.load(agent.policy_variables())

  def act(obs, rng, bounds):
    del bounds
    mean = policy.mean(obs[None])[0]
    return mean + sigma * rng.standard_normal(mean.shape) if sigma > 0 else mean
  return act


def uniform_actor(obs, rng, bounds):
  del obs
  return rng.uniform(*bounds)


def policy_rollouts(agent, task: str, episodes: int, seed: int, source: dict,
                    sigma: float = 0.0) -> Demonstrations:
  """Episodes of a trained policy's mean action (plus noise of scale sigma): expert
  demonstrations (`source.kind` "expert"), or failures made of a policy ("noisy_expert",
  "checkpoint")."""
  return rollout(task, policy_actor(agent, sigma), episode_seeds(seed, episodes),
                 {**source, "seed": seed})


def expert(agent, task: str, episodes: int, seed: int, info: dict) -> Demonstrations:
  """Expert demonstrations: the policy's mean action, as launch/collect_demos.py records them."""
  return policy_rollouts(agent, task, episodes, seed, {"kind": "expert", **info})


def expert_of(act_on: Callable[[np.ndarray], np.ndarray], task: str, episodes: int, seed: int,
              info: dict) -> Demonstrations:
  """Expert demonstrations of any deterministic policy `act_on(observation) -> action` (an
  expert from another library, such as rlff.data.sac_experts'); `info` says what made it."""
  return rollout(task, lambda obs, rng, bounds: act_on(obs), episode_seeds(seed, episodes),
                 {"kind": "expert", **info, "seed": seed})
