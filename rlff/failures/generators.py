"""The generators of failed experiences.

A failed experience is a trajectory that does not reach the desired outcome: its dense return
is below the expert's by a margin. Every generator records how it made its set
(kind, parameters, seed) in `metadata.source`, and every set has per-episode dense returns.

  random_actions  the paper's: expert demonstrations with each action replaced by a uniform
                  random action within the bounds, states kept. `rewards` and returns are those
                  of replaying the random actions from each episode's start state (0 after the
                  replay terminates, in tasks where the robot can fall).
  random_policy   rollouts of a uniform random policy.
  noisy_expert    rollouts of the expert's mean action plus Gaussian noise of scale sigma.
  checkpoint      deterministic rollouts of an early checkpoint of a run.
  margin_filter   keeps the episodes whose return is below margin x the expert's mean return.
"""

import numpy as np

from rlff.data import experts
from rlff.data.demos import Demonstrations
from rlff.envs import make_environment
from rlff.errors import UserError

KINDS = ("random_actions", "random_policy", "noisy_expert", "checkpoint")


def random_policy(task: str, episodes: int, seed: int) -> Demonstrations:
  return experts.rollout(task, experts.uniform_actor, experts.episode_seeds(seed, episodes),
                         {"kind": "random_policy", "seed": seed})


def noisy_expert(agent, task: str, sigma: float, episodes: int, seed: int,
                 info: dict) -> Demonstrations:
  if not sigma > 0:
    raise UserError(f"noisy_expert needs sigma > 0, got {sigma!r}")
  return experts.policy_rollouts(agent, task, episodes, seed,
                                 {"kind": "noisy_expert", "sigma": sigma, **info}, sigma=sigma)


def early_checkpoint(agent, task: str, episodes: int, seed: int, info: dict) -> Demonstrations:
  """Deterministic rollouts of an under-trained checkpoint of a run."""
  return experts.policy_rollouts(agent, task, episodes, seed, {"kind": "checkpoint", **info})


def random_actions(demos: Demonstrations, seed: int) -> Demonstrations:
  """The paper's failures: states kept, every action uniform within the action bounds."""
  bounds = demos.metadata["action_bounds"]
  low = np.asarray(bounds["minimum"], np.float32)
  high = np.asarray(bounds["maximum"], np.float32)
  rng = np.random.default_rng(seed)
  actions = rng.uniform(low, high, size=demos.actions.shape).astype(np.float32)
  task = demos.task
  seeds = demos.metadata.get("episode_seeds")
  if seeds is None or len(seeds) != demos.num_episodes:
    raise UserError("random_actions needs the demonstrations' episode_seeds to replay the "
                    "random actions from the same start states")
  rewards = np.zeros(len(demos.rewards), np.float32)
  for episode, (seed_i, part) in enumerate(zip(seeds, demos.episode_slices())):
    env = make_environment(task, int(seed_i))
    env.reset()
    for t in range(part.start, part.stop):
      timestep = env.step(actions[t])
      rewards[t] = timestep.reward
      if timestep.last() and t != part.stop - 1:
        if timestep.discount == 0:  # The replay fell (a task that terminates): no more reward.
          break
        raise UserError(f"episode {episode} replays shorter than recorded")
  source = {"kind": "random_actions", "seed": seed, "from": demos.metadata.get("source"),
            "rewards": "replay of the random actions from each episode's start state"}
  metadata = dict(demos.metadata, source=source)
  return Demonstrations(demos.observations.copy(), actions, rewards, demos.episode_starts.copy(),
                        metadata)


def margin_filter(demos: Demonstrations, margin: float, expert_return: float) -> Demonstrations:
  """Keeps episodes with dense return < margin x expert_return; says how many were kept."""
  if not 0 < margin:
    raise UserError(f"margin must be > 0, got {margin!r}")
  returns = demos.episode_returns()
  keep = [i for i, r in enumerate(returns) if r < margin * expert_return]
  if not keep:
    raise UserError(f"margin filter kept no episode: returns {np.round(returns, 1).tolist()} are "
                    f"all >= {margin} x {expert_return:.1f}")
  kept = demos.select_episodes(keep)
  kept.metadata["source"] = dict(demos.metadata["source"], margin=margin,
                                 expert_return=float(expert_return), kept=len(keep),
                                 total=demos.num_episodes)
  return kept
