"""One training iteration, end to end: collect -> learner step (the method relabels the reward,
PPO updates) -> metrics row, then evaluation when it is due; and the run's checkpoint.

With `runtime.policy_lag = 1` an iteration learns from the rollout collected during the last
update and has the actors collect the next one, with the parameters before this update, while
it updates: collect(theta_k) runs beside update(rollout_k) -> theta_k+1.

The checkpoint holds the learner (agent with its normalizer, optimizer, reward scaler, method
state, RNG), every actor's state (environments mid-episode, RNG) and, with policy lag, the
rollout collected ahead and the parameters it was collected with, so a resume continues
exactly where it stopped.
"""

import dataclasses
import math
import pathlib
import time

import numpy as np
import torch

from rlff.agent.rollout import Rollout
from rlff.envs import PhysicsError
from rlff.errors import UserError
from rlff.runtime import ActorFailure
from rlff.training import checkpoint, rundirs
from rlff.training.evaluation import eval_seeds
from rlff.training.schedule import Progress, advance, due, next_evaluation


def _episode_metrics(episodes: list[dict]) -> dict:
  """Means over the training episodes that ended in this iteration (dense return first)."""
  row = {"train/episodes": len(episodes)}
  if episodes:
    row["train/episode_return"] = float(np.mean([e["dense_return"] for e in episodes]))
    row["train/episode_return_sparse"] = float(np.mean([e["sparse_return"] for e in episodes]))
    row["train/episode_length"] = float(np.mean([e["length"] for e in episodes]))
    forward = [e.get("forward_return", np.nan) for e in episodes]
    if np.all(np.isfinite(forward)):  # A task with a forward term (Gymnasium's).
      row["train/episode_forward"] = float(np.mean(forward))
  return row


def _last_line(error: BaseException) -> str:
  lines = [line.strip() for line in str(error).splitlines() if line.strip()]
  return lines[-1] if lines else type(error).__name__


def _non_finite(metrics: dict, learner) -> str:
  """What went non-finite in an update ('' if nothing): a loss, or the agent's parameters."""
  losses = [k for k, v in metrics.items() if k.startswith("loss/") and not math.isfinite(v)]
  if losses:
    return ", ".join(losses)
  bad = [name for name, t in learner.agent.named_parameters() if not torch.isfinite(t).all()]
  return f"parameters ({', '.join(bad)})" if bad else ""


class Run:
  """A run's parts once built, and what one iteration does with them."""

  def __init__(self, config, run_dir: pathlib.Path, learner, runtime, logger, state):
    self.config, self.run_dir, self.ckpt_dir = config, run_dir, run_dir / "checkpoints"
    self.learner, self.runtime, self.logger = learner, runtime, logger
    self.progress = Progress(**state["progress"]) if state else Progress()
    self.eval_return = state.get("eval_return") if state else None
    self.train_return = None
    self.eval_seeds = eval_seeds(config.seed, config.eval.episodes)
    # Policy lag 1: the rollout collected ahead (None before the first and after the last
    # iteration, or when the actors failed collecting it) and the parameters it is collected with.
    ahead = checkpoint.to_numpy(state.get("ahead")) if state else None
    self.ahead = Rollout(**ahead["rollout"]) if ahead and ahead["rollout"] else None
    self.ahead_variables = ahead["variables"] if ahead else None
    self.ahead_seconds = ahead["seconds"] if ahead else None  # Its collection's span.

  def save(self) -> None:
    ahead = None if not self.config.runtime.policy_lag else {
        "variables": self.ahead_variables, "rollout": self.ahead and self.ahead.state(),
        "seconds": self.ahead_seconds}
    checkpoint.save(self.ckpt_dir, self.progress.step, {
        "learner": self.learner.save(), "actors": self.runtime.save(),
        "progress": dataclasses.asdict(self.progress), "eval_return": self.eval_return,
        "ahead": ahead}, keep=self.config.checkpoint.keep)

  def evaluate(self) -> dict:
    """Deterministic dense-reward evaluation, on the actors (split among them, between two
    iterations); keeps the best policy so far as best.pt (the policy experts are made from)."""
    agent, p = self.learner.agent, self.progress
    start = time.perf_counter()
    episodes = self.runtime.evaluate(self.learner.policy_variables(), self.eval_seeds)
    returns = [e["return"] for e in episodes]
    forward = [e["forward"] for e in episodes]
    mean = float(np.mean(returns))
    if mean > p.best_eval:
      p.best_eval = mean
      checkpoint.write(self.ckpt_dir / rundirs.BEST,
                       {"agent": agent.state_dict(), "step": p.step, "eval_return": mean})
    e = self.config.eval
    p.next_eval = next_evaluation(p.step, self.config.steps, e.every_steps, e.early_every_steps,
                                  e.final_evaluations)
    self.eval_return = mean
    row = {"eval/episode_return": mean, "eval/episode_return_std": float(np.std(returns)),
           "perf/eval_seconds": time.perf_counter() - start}
    if all(f is not None for f in forward):  # Standing is not walking: the forward term too.
      row["eval/episode_forward"] = float(np.mean(forward))
    return row

  def iteration(self) -> dict:
    """Collect, update, evaluate if due; returns the metrics row (written here). With policy
    lag the update learns from the rollout collected during the last one while the actors
    collect the next (begin_collect ... end_collect around it)."""
    c, p = self.config, self.progress
    start = time.perf_counter()
    variables = self.learner.policy_variables()
    lag = c.runtime.policy_lag
    if not lag:
      rollout = self._on_actors(lambda: self.runtime.collect(variables))
      collect_seconds = time.perf_counter() - start
    else:
      rollout, collect_seconds = self._lagged_rollout(variables)
    ahead = lag and p.step + rollout.num_steps < c.steps  # Not past the run's end.
    if ahead:
      begun = time.perf_counter()
      self._on_actors(lambda: self.runtime.begin_collect(variables))
    if lag:  # Once the next collection has begun (a failure before keeps `ahead`).
      self.ahead, self.ahead_variables = None, variables
    metrics = self.learner.step(rollout)
    bad = _non_finite(metrics, self.learner)
    if bad:
      self._diverged(f"non-finite {bad} after the update")
    p.step += rollout.num_steps
    p.iteration += 1
    row = {"step": p.step, "iteration": p.iteration, **metrics,
           **_episode_metrics(rollout.episodes)}
    self.train_return = row.get("train/episode_return", self.train_return)
    if ahead:  # The span from begin to end bounds the actors' time from above.
      self.ahead = self._on_actors(self.runtime.end_collect, row).copy()
      self.ahead_seconds = time.perf_counter() - begun
    if p.step >= c.steps or due(p.step, p.next_eval, c.eval.every_steps):
      row.update(self._on_actors(self.evaluate, row))
    elapsed = time.perf_counter() - start
    p.wall_time += elapsed
    row.update({"wall_time": p.wall_time, "perf/sps": rollout.num_steps / elapsed,
                "perf/actor_sps": rollout.num_steps / collect_seconds})
    self.logger.write(row)
    return row

  def _lagged_rollout(self, variables: np.ndarray) -> tuple[Rollout, float]:
    """The rollout collected during the last update and its collection's span; the first
    iteration (or the first after a failure) collects it now, with the parameters it was due
    to be collected with. It stays `ahead` until the next collection has begun."""
    if self.ahead is None:
      start = time.perf_counter()
      behaviour = variables if self.ahead_variables is None else self.ahead_variables
      self.ahead = self._on_actors(lambda: self.runtime.collect(behaviour)).copy()
      self.ahead_seconds = time.perf_counter() - start
    return self.ahead, self.ahead_seconds

  def _on_actors(self, work, row: dict | None = None):
    """`work()`, stopping the run cleanly if the actors fail past their restart budget (with a
    checkpoint: the actors' states are still those of the start of their unroll; `row`, the
    metrics of an update already made, is written first) or the physics diverges."""
    try:
      return work()
    except ActorFailure as e:
      if row is not None:
        self.logger.write(row)
      self.save()
      raise UserError(f"{e}; stopped at step {self.progress.step} with a checkpoint "
                      f"(continue with --resume --run_dir={self.run_dir})") from None
    except PhysicsError as e:  # On any runtime: Ray's error is an instance of its cause.
      self._diverged(f"the physics diverged ({_last_line(e)})")

  def _diverged(self, what: str):
    """Stops the run, writing nothing more: the metrics and checkpoints on disk are all finite."""
    kept = checkpoint.latest(self.ckpt_dir)
    left = (f"the last good checkpoint ({kept.name}) is kept" if kept
            else "no checkpoint was written yet")
    raise UserError(f"iteration {self.progress.iteration + 1}: {what}; stopped, {left}"
                    " (a smaller ppo.learning_rate may help)") from None

  def checkpoint_if_due(self, stopping: bool) -> None:
    c, p = self.config, self.progress
    if p.step >= c.steps or stopping or due(p.step, p.next_checkpoint, c.checkpoint.every_steps):
      p.next_checkpoint = advance(p.step, p.next_checkpoint, c.checkpoint.every_steps)
      self.save()
