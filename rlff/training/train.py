"""A run from start to end: its config resolved, its directory checked and locked, its parts
built or restored from the checkpoint it resumes, then the loop of iterations
(rlff/training/iteration.py: what one iteration does), each followed by a checkpoint and a
progress line when they are due, until its steps are done or a stop is asked for (Ctrl-C,
SIGTERM, a callback): then a checkpoint, and `resume` continues exactly where it stopped.
"""

import json
import pathlib

import ml_collections
import threadpoolctl
import torch
from absl import logging

from rlff.agent.actor import regroup_states
from rlff.errors import UserError
from rlff.training import build, checkpoint, rundirs
from rlff.training.config import resolve
from rlff.training.metrics import MetricsLogger
from rlff.training.resume import checkpoint_to_resume, record_inexact_changes
from rlff.training.iteration import Run
from rlff.training.schedule import ProgressLine, StopRequest
from rlff.files import atomic_write, check_path
from rlff.runtime import make_runtime


def _prepare(run_dir: pathlib.Path, restart: bool, lock: rundirs.Lock) -> None:
  """Checks where the run goes (its path was checked by files.check_path); locks it if it
  exists (a new one is locked once created)."""
  if run_dir.exists() and not run_dir.is_dir():
    raise UserError(f"--run_dir {run_dir} is a file, not a directory")
  if not run_dir.exists():
    return
  lock.acquire()
  if restart:
    lock.release()
    logging.warning("--restart: moved the old %s aside to %s", run_dir,
                    rundirs.move_aside(run_dir))


def train(config: ml_collections.ConfigDict, run_dir, resume: bool = False,
          tensorboard: bool = True, callback=None, restart: bool = False) -> dict:
  """Trains to config.steps; returns {'step', 'eval_return', 'stopped', 'run_dir'}.

  `callback(row)` sees each metrics row; returning True stops the run as SIGTERM would
  (checkpoint, then return with stopped=True). `restart` moves an existing run directory aside
  first. The run directory is locked while the run is in it.
  """
  check_path(run_dir, "--run_dir")
  run_dir = pathlib.Path(run_dir)
  if resume and restart:
    raise UserError("--resume continues a run and --restart starts it over: pick one")
  recorded = rundirs.load_config(run_dir).to_dict() if resume and (
      run_dir / "config.json").is_file() else None
  layout_lines = []  # Logged once the run is sure to start: bad input stays one line.
  # An update the layout chose to compile may fall back to the eager one; an asked-for one not.
  may_fall_back = config.runtime.compiled_update is None
  config = resolve(config, recorded, log_layout=layout_lines.append)
  lock = rundirs.Lock(run_dir)
  try:
    _prepare(run_dir, restart, lock)
    return _train(config, run_dir, resume, tensorboard, callback, lock, layout_lines[0],
                  may_fall_back)
  finally:
    lock.release()


def _make_and_lock(run_dir: pathlib.Path, lock: rundirs.Lock) -> None:
  """The run directory, made where it is missing and held from the moment it exists."""
  try:
    run_dir.mkdir(parents=True, exist_ok=True)
  except OSError as e:
    raise UserError(f"cannot create the run directory {run_dir}: {e.strerror}") from None
  lock.acquire()


def _train(config, run_dir: pathlib.Path, resume: bool, tensorboard: bool, callback,
           lock: rundirs.Lock, layout_line: str, may_fall_back: bool) -> dict:
  config_json = json.loads(config.to_json())
  found = checkpoint_to_resume(run_dir, config_json, resume)
  torch.manual_seed(config.seed)
  torch.set_num_threads(config.runtime.learner_threads)
  threadpoolctl.threadpool_limits(config.runtime.learner_threads, user_api="blas")  # numpy's.
  learner, (obs_dim, act_dim), total_iterations = build.learner_for(config, may_fall_back)
  config_json = json.loads(config.to_json())  # As it runs: a fallen-back update is recorded.
  batch = config.ppo.num_envs * config.ppo.unroll_length
  total_steps = total_iterations * batch  # Whole iterations: the run ends here, not at steps.

  _make_and_lock(run_dir, lock)
  logging.info(layout_line)
  state = checkpoint.load(found) if found is not None else None
  if state is not None:
    record_inexact_changes(run_dir, config_json, state["progress"]["iteration"])
  atomic_write(run_dir / "config.json", json.dumps(config_json, indent=2, sort_keys=True) + "\n")
  if state is not None:
    learner.restore(state["learner"])
    logging.info("resuming %s from step %d", run_dir, state["progress"]["step"])
    if state["progress"]["step"] >= config.steps:
      logging.info("%s is complete at step %d", run_dir, state["progress"]["step"])
      return {"step": state["progress"]["step"], "eval_return": state.get("eval_return"),
              "stopped": False, "run_dir": str(run_dir)}

  runtime = make_runtime(config.runtime.kind, build.actor_plan(config, obs_dim, act_dim),
                         max_restarts=config.runtime.max_restarts, address=config.runtime.address,
                         actor_timeout_s=config.runtime.actor_timeout_s,
                         connect_timeout_s=config.runtime.connect_timeout_s)
  logger = MetricsLogger(run_dir, start_step=state["progress"]["step"] if state else 0,
                         tensorboard=tensorboard)
  run = Run(config, run_dir, learner, runtime, logger, state)
  stopped = False
  try:
    runtime.start(learner.policy_variables())
    if state is not None:  # The run may have had another number of actors.
      runtime.restore(regroup_states(checkpoint.to_numpy(state["actors"]),
                                     runtime.plan.envs_per_actor))
    if total_steps != config.steps:
      logging.info("steps=%d is rounded up to %d: %d whole iterations of %d steps",
                   config.steps, total_steps, total_iterations, batch)
    progress_line = ProgressLine(total_steps)
    with StopRequest() as stop:
      while run.progress.step < config.steps and not stopped:
        row = run.iteration()
        if callback is not None and callback(row):
          stop.requested = True
        run.checkpoint_if_due(stop.requested)
        progress_line.maybe_log(run.progress, run.train_return, run.eval_return,
                                force=run.progress.step >= config.steps or stop.requested)
        stopped = stop.requested
  finally:
    runtime.close()
    logger.close()
  return {"step": run.progress.step, "eval_return": run.eval_return, "stopped": stopped,
          "run_dir": str(run_dir)}
