"""The train loop: build everything from a config, iterate, evaluate, log, checkpoint, resume.

One iteration: runtime.collect(learner params) -> learner.step(rollout) -> metrics row. The
checkpoint holds the learner (agent with its normalizer, optimizer, reward scaler, RNG) and every
actor's state (environments mid-episode, RNG), so `resume` continues exactly where it stopped.
"""

import dataclasses
import functools
import json
import math
import pathlib
import signal
import time

import ml_collections
import numpy as np
import torch
from absl import logging

from rlff import checkpoint, reference, shaping
from rlff.actor import build_actor, regroup_states
from rlff.config import resolve
from rlff.discriminator import Discriminator, DiscriminatorTrainer, as_tensors
from rlff.envs import make_environment
from rlff.errors import UserError
from rlff.evaluation import Evaluator
from rlff.files import atomic_write
from rlff.learner import Learner
from rlff.logger import MetricsLogger
from rlff.networks import Agent
from rlff.runtime import ActorFailure, ActorLayout, make_runtime
from rlff.runs import BEST

EVAL_SEED_OFFSET = 1_000_003  # Evaluation episodes never share a seed with training envs.


def default_run_dir(config, root="runs") -> pathlib.Path:
  return pathlib.Path(root) / config.task / f"{config.method}-alpha{config.alpha}" / f"seed{config.seed}"


def make_agent(config, obs_dim: int, act_dim: int) -> Agent:
  n = config.network
  return Agent(obs_dim, act_dim, tuple(n.policy_hidden), tuple(n.value_hidden), n.activation,
               n.init_log_std)


def env_specs(task: str) -> tuple[int, int]:
  env = make_environment(task, seed=0)
  dims = env.observation_spec().shape[0], env.action_spec().shape[0]
  env.close()
  return dims


def actor_layout(config, obs_dim: int, act_dim: int) -> ActorLayout:
  """Splits config.ppo.num_envs over config.runtime.num_actors. Every seed (environment and
  action noise) depends only on the run seed and the environment's index, so the number of
  actors and the runtime do not change what is sampled."""
  num_envs, num_actors = config.ppo.num_envs, config.runtime.num_actors
  sizes = [num_envs // num_actors + (i < num_envs % num_actors) for i in range(num_actors)]
  make_env = functools.partial(make_environment, config.task, alpha=config.alpha,
                               sparse_mode=config.sparse_mode)
  make = functools.partial(make_agent, config, obs_dim, act_dim)
  recipes, start = [], 0
  for size in sizes:
    env_seeds = [config.seed * 10_000 + start + j for j in range(size)]
    recipes.append(functools.partial(build_actor, make_env, make, env_seeds))
    start += size
  return ActorLayout(tuple(recipes), tuple(sizes), config.ppo.unroll_length, obs_dim, act_dim)


def make_learner(config, agent: Agent, obs_dim: int, act_dim: int,
                 total_iterations: int) -> Learner:
  """The learner for config.method: its reward function, and for methods with reference data
  the discriminator and the data (loaded and validated here, before any training)."""
  method = shaping.METHODS[config.method]
  discriminator = reference_data = None
  if method.reference is not None:
    data = (reference.failed_experiences(config) if method.reference == "failures"
            else reference.expert_demonstrations(config))
    reference_data = as_tensors(data)
    d = config.discriminator
    discriminator = DiscriminatorTrainer(
        Discriminator(obs_dim, act_dim, tuple(d.hidden), d.activation), d, seed=config.seed)
  shaping_kwargs = dict(config.shaping.to_dict())
  return Learner(agent, config.ppo, config.ppo.num_envs, total_iterations, method,
                 seed=config.seed, shaping_kwargs=shaping_kwargs, discriminator=discriminator,
                 reference=reference_data)


@dataclasses.dataclass
class Progress:
  """Counters saved with each checkpoint."""
  step: int = 0
  iteration: int = 0
  next_eval: int = 0
  next_checkpoint: int = 0
  wall_time: float = 0.0
  best_eval: float = float("-inf")


# Fields a resumed run may change: the length, and where its actors run (every runtime gives
# the same samples for the same seed; another number of actors, the same to float rounding).
RESUMABLE_CHANGES = ("steps", "runtime.kind", "runtime.num_actors", "runtime.address",
                     "runtime.max_restarts")


def _config_differences(old: dict, new: dict, prefix="") -> list[str]:
  diffs = []
  for key in sorted(set(old) | set(new)):
    a, b = old.get(key), new.get(key)
    if f"{prefix}{key}" in RESUMABLE_CHANGES:
      continue
    if isinstance(a, dict) and isinstance(b, dict):
      diffs += _config_differences(a, b, f"{prefix}{key}.")
    elif a != b:
      diffs.append(f"{prefix}{key}: {a!r} -> {b!r}")
  return diffs


class _StopRequest:
  """Turns SIGINT/SIGTERM into a flag checked between iterations (a second signal aborts)."""

  def __init__(self):
    self.requested = False
    self._previous = {}

  def __enter__(self):
    for sig in (signal.SIGINT, signal.SIGTERM):
      self._previous[sig] = signal.signal(sig, self._handle)
    return self

  def _handle(self, signum, frame):
    del frame
    if self.requested:
      raise KeyboardInterrupt
    logging.warning("%s received: finishing this iteration, saving a checkpoint, exiting",
                    signal.Signals(signum).name)
    self.requested = True

  def __exit__(self, *exc):
    for sig, handler in self._previous.items():
      signal.signal(sig, handler)


def train(config: ml_collections.ConfigDict, run_dir, resume: bool = False,
          tensorboard: bool = True, callback=None) -> dict:
  """Trains to config.steps; returns {'step', 'eval_return', 'stopped', 'run_dir'}.

  `callback(row)` sees each metrics row; returning True stops the run as SIGTERM would
  (checkpoint, then return with stopped=True).
  """
  config = resolve(config)
  run_dir = pathlib.Path(run_dir)
  ckpt_dir = run_dir / "checkpoints"
  config_json = json.loads(config.to_json())
  found = checkpoint.latest(ckpt_dir)
  if found is not None and not resume:
    raise UserError(f"{run_dir} already holds a run; pass --resume to continue it or pick "
                    "another --run_dir")
  if resume and (run_dir / "config.json").exists():
    stored = json.loads((run_dir / "config.json").read_text())
    differences = _config_differences(stored, config_json)
    if differences:
      raise UserError(f"cannot resume {run_dir} with a different config ({'; '.join(differences)}); "
                      f"only {', '.join(RESUMABLE_CHANGES)} may change")
  torch.manual_seed(config.seed)
  torch.set_num_threads(config.runtime.learner_threads)
  obs_dim, act_dim = env_specs(config.task)
  batch = config.ppo.num_envs * config.ppo.unroll_length
  total_iterations = math.ceil(config.steps / batch)
  agent = make_agent(config, obs_dim, act_dim)
  learner = make_learner(config, agent, obs_dim, act_dim, total_iterations)  # Loads data.

  run_dir.mkdir(parents=True, exist_ok=True)
  atomic_write(run_dir / "config.json", json.dumps(config_json, indent=2, sort_keys=True) + "\n")
  progress = Progress()
  state = None
  if found is not None:
    state = checkpoint.load(found)
    learner.load_state_dict(state["learner"])
    progress = Progress(**state["progress"])
    logging.info("resuming %s from step %d", run_dir, progress.step)
  if progress.step >= config.steps:
    logging.info("%s is complete at step %d", run_dir, progress.step)
    return {"step": progress.step, "eval_return": state.get("eval_return"), "stopped": False,
            "run_dir": str(run_dir)}

  evaluator = Evaluator(config.task, [EVAL_SEED_OFFSET + config.seed * 1000 + i
                                      for i in range(config.eval.episodes)])
  logger = MetricsLogger(run_dir, start_step=progress.step,
                         tensorboard=tensorboard)
  eval_return = state.get("eval_return") if state else None
  runtime = make_runtime(config.runtime.kind, actor_layout(config, obs_dim, act_dim),
                         max_restarts=config.runtime.max_restarts, address=config.runtime.address)
  stopped = False
  try:
    runtime.start(learner.policy_variables())
    if state is not None:  # The run may have had another number of actors.
      runtime.set_actor_states(regroup_states(checkpoint.to_numpy(state["actors"]),
                                              runtime.layout.envs_per_actor))

    def save():
      checkpoint.save(ckpt_dir, progress.step, {
          "learner": learner.state_dict(), "actors": runtime.get_actor_states(),
          "progress": dataclasses.asdict(progress), "eval_return": eval_return},
          keep=config.checkpoint.keep)

    last_print, train_return = time.perf_counter(), None
    with _StopRequest() as stop:
      while progress.step < config.steps:
        start = time.perf_counter()
        try:
          rollout = runtime.collect(learner.policy_variables())
        except ActorFailure as e:  # The actors' states are still those of the last iteration.
          save()
          raise UserError(f"{e}; stopped at step {progress.step} with a checkpoint "
                          f"(continue with --resume --run_dir={run_dir})") from None
        collect_seconds = time.perf_counter() - start
        metrics = learner.step(rollout)
        progress.step += rollout.num_steps
        progress.iteration += 1
        row = {"step": progress.step, "iteration": progress.iteration, **metrics,
               **_episode_metrics(rollout.episodes)}
        train_return = row.get("train/episode_return", train_return)
        final = progress.step >= config.steps
        if final or (config.eval.every_steps and progress.step >= progress.next_eval):
          row.update(_evaluate(evaluator, agent, config, progress, ckpt_dir))
          eval_return = row["eval/episode_return"]
        elapsed = time.perf_counter() - start
        progress.wall_time += elapsed
        row.update({"wall_time": progress.wall_time, "perf/sps": rollout.num_steps / elapsed,
                    "perf/actor_sps": rollout.num_steps / collect_seconds})
        logger.write(row)
        if callback is not None and callback(row):
          stop.requested = True
        if final or stop.requested or (config.checkpoint.every_steps
                                       and progress.step >= progress.next_checkpoint):
          while config.checkpoint.every_steps and progress.next_checkpoint <= progress.step:
            progress.next_checkpoint += config.checkpoint.every_steps
          save()
        if time.perf_counter() - last_print > 10 or final or stop.requested:
          last_print = time.perf_counter()
          sps = progress.step / max(progress.wall_time, 1e-9)
          eta = (config.steps - progress.step) / max(sps, 1e-9)
          logging.info("step %d/%d  %.0f steps/s  ETA %s  train return %s  eval return %s",
                       progress.step, config.steps, sps, _duration(eta),
                       _fmt(train_return), _fmt(eval_return))
        if stop.requested:
          stopped = True
          break
  finally:
    runtime.close()
    logger.close()
  return {"step": progress.step, "eval_return": eval_return, "stopped": stopped,
          "run_dir": str(run_dir)}


def _episode_metrics(episodes: list[dict]) -> dict:
  """Means over the training episodes that ended in this iteration (dense return first)."""
  row = {"train/episodes": len(episodes)}
  if episodes:
    row["train/episode_return"] = float(np.mean([e["dense_return"] for e in episodes]))
    row["train/episode_return_sparse"] = float(np.mean([e["sparse_return"] for e in episodes]))
    row["train/episode_length"] = float(np.mean([e["length"] for e in episodes]))
  return row


def _evaluate(evaluator: Evaluator, agent, config, progress: Progress, ckpt_dir) -> dict:
  """Deterministic dense-reward evaluation; keeps the best policy so far as best.pt (the
  policy experts are made from) and schedules the next evaluation."""
  returns = evaluator(agent)
  mean = float(np.mean(returns))
  if mean > progress.best_eval:
    progress.best_eval = mean
    checkpoint.write(pathlib.Path(ckpt_dir) / BEST,
                     {"agent": agent.state_dict(), "step": progress.step, "eval_return": mean})
  while config.eval.every_steps and progress.next_eval <= progress.step:
    progress.next_eval += config.eval.every_steps
  return {"eval/episode_return": mean, "eval/episode_return_std": float(np.std(returns))}


def _duration(seconds: float) -> str:
  seconds = int(seconds)
  return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def _fmt(value) -> str:
  return "-" if value is None else f"{value:.1f}"
