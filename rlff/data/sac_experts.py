"""Experts from Stable-Baselines3's SAC, for tasks where rlff's PPO does not reach an expert's
return in the time a machine has (hopper-hop, humanoid-walk, Humanoid-v5, ...).

What POfD and GAIL imitate, and what rlff's failures are built on, needs only a policy that does
the task; which algorithm made it does not matter to them, and every set's metadata says which
did. This is an optional extra (`pip install -e '.[experts]'`): nothing in training imports it.

SAC trains on rlff's own dense environment stack (`make_environment(task, seed)`, alpha = 1),
seen through Gymnasium's API, so the expert acts on exactly the flat observation rlff's sets
record (the same keys in the same order) and termination is told from truncation as rlff does.
A run directory holds `expert.json` (what was asked), `model.zip` and `replay.pkl` (SB3's own
formats, written by SB3 and replaced atomically), `best.zip` (the highest evaluation so far)
and `curve.csv` (step, evaluation return mean/std/min, wall seconds). Training goes in chunks;
a stopped job started again with the same command continues from the last chunk. The buffer is
the one part too big to carry to another machine (≈ 150 MB); a directory without it continues
after `learning_starts` steps that refill it.
"""

import csv
import json
import os
import pathlib
import time

import numpy as np

from rlff.agent.episodes import run_episodes
from rlff.envs import make_environment
from rlff.errors import UserError

EVAL_SEED_OFFSET = 3_000_017  # Evaluation episodes never share seeds with training or demos.
CURVE_FIELDS = ("step", "eval_mean", "eval_std", "eval_min", "wall_seconds")


def gymnasium_view(task: str, seed: int):
  """rlff's dense dm_env stack of a task behind Gymnasium's API (a `gymnasium.Env`): a flat
  float32 observation, `terminated` for a LAST step with discount 0 (the robot fell),
  `truncated` for a time limit. Gymnasium is imported here: SB3 needs it, rlff's suite does not."""
  import gymnasium

  class GymnasiumView(gymnasium.Env):

    def __init__(self):
      self.env = make_environment(task, seed)
      obs, act = self.env.observation_spec(), self.env.action_spec()
      self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, obs.shape, np.float32)
      self.action_space = gymnasium.spaces.Box(act.minimum.astype(np.float32),
                                               act.maximum.astype(np.float32), dtype=np.float32)

    def reset(self, *, seed=None, options=None):
      del options
      if seed is not None:
        self.env.reseed(seed)
      return self.env.reset().observation, {}

    def step(self, action):
      timestep = self.env.step(np.asarray(action, np.float32))
      ended = timestep.last()
      return (timestep.observation, float(timestep.reward), ended and timestep.discount == 0.0,
              ended and timestep.discount != 0.0, {})

  return GymnasiumView()


def _sb3():
  try:
    import stable_baselines3
  except ImportError:
    raise UserError("SAC experts need Stable-Baselines3: pip install -e '.[experts]'") from None
  return stable_baselines3


def evaluate(model, task: str, episodes: int) -> np.ndarray:
  """Dense returns of `episodes` deterministic episodes, one per fixed evaluation seed."""
  envs = [make_environment(task, EVAL_SEED_OFFSET + i) for i in range(episodes)]
  act = lambda obs: model.predict(obs, deterministic=True)[0]
  return run_episodes(envs, act)


def _replace_atomically(save, path: pathlib.Path) -> None:
  """Calls save(temporary path) and renames it over `path`: a kill mid-write leaves the old."""
  tmp = path.with_name(path.name + ".tmp")
  save(tmp)
  written = tmp if tmp.exists() else tmp.with_name(tmp.name + ".zip")  # SB3 may add ".zip".
  os.replace(written, path)


def _write_spec(run_dir: pathlib.Path, sb3, task: str, seed: int, steps: int,
                hyperparameters: dict | None) -> dict:
  """Writes (or updates) `expert.json`, what the directory's expert is; a directory that holds
  another task's or seed's expert is refused, so two experts never mix in one buffer."""
  asked = {"task": task, "seed": seed, "learner": "sac",
           "learner_version": f"stable-baselines3 {sb3.__version__}",
           "hyperparameters": {"learning_starts": 10_000, **(hyperparameters or {})}}
  spec_path = run_dir / "expert.json"
  if spec_path.exists():
    stored = json.loads(spec_path.read_text())
    if (stored["task"], stored["seed"]) != (task, seed):
      raise UserError(f"{run_dir} holds a {stored['task']} expert (seed {stored['seed']}), "
                      f"not {task} (seed {seed})")
    asked = stored
  asked["steps"] = steps
  spec_path.write_text(json.dumps(asked, indent=2, sort_keys=True) + "\n")
  return asked


def _append_row(curve_path: pathlib.Path, row: dict) -> None:
  new_file = not curve_path.exists()
  with open(curve_path, "a", newline="") as f:
    writer = csv.DictWriter(f, CURVE_FIELDS)
    if new_file:
      writer.writeheader()
    writer.writerow(row)


def train(task: str, run_dir, steps: int, seed: int = 0, chunk: int = 25_000,
          eval_episodes: int = 10, hyperparameters: dict | None = None,
          hours: float | None = None) -> dict:
  """Trains (or continues) SAC on `task` to `steps` environment steps, or until the curve's
  wall clock reaches `hours` (checked between chunks, so over by at most one); returns
  {'steps': trained, 'best_eval': the highest evaluation's mean}.

  The budget is the curve's own clock, summed over every job that continued it, so an expert
  trained in several stretches still gets the hours asked for and no more."""
  sb3 = _sb3()
  import torch
  torch.set_num_threads(1)  # The networks are small; a second job gets the other core.
  run_dir = pathlib.Path(run_dir)
  run_dir.mkdir(parents=True, exist_ok=True)
  asked = _write_spec(run_dir, sb3, task, seed, steps, hyperparameters)
  env = gymnasium_view(task, seed)
  model_path, replay_path = run_dir / "model.zip", run_dir / "replay.pkl"
  if model_path.exists():
    model = sb3.SAC.load(model_path, env=env, device="cpu")
    if replay_path.exists():
      model.load_replay_buffer(replay_path)
    else:  # Carried to another machine without its buffer: refill it as a new SAC would,
      # before updating again, instead of fitting the critics to a handful of transitions.
      model.learning_starts = model.num_timesteps + asked["hyperparameters"]["learning_starts"]
      print(f"{task}: no replay buffer in {run_dir}; {asked['hyperparameters']['learning_starts']} "
            "steps refill it before training goes on", flush=True)
  else:
    model = sb3.SAC("MlpPolicy", env, seed=seed, device="cpu", verbose=0,
                    **asked["hyperparameters"])
  # The curve is this module's record; SB3's default logger would leave an empty SB3-<time>
  # directory in the temporary directory at every learn().
  model.set_logger(sb3.common.logger.Logger(folder=None, output_formats=[]))
  curve_path = run_dir / "curve.csv"
  rows = list(csv.DictReader(open(curve_path, newline=""))) if curve_path.exists() else []
  best = max((float(r["eval_mean"]) for r in rows), default=-np.inf)
  wall = float(rows[-1]["wall_seconds"]) if rows else 0.0
  budget = np.inf if hours is None else hours * 3600.0
  while model.num_timesteps < steps and wall < budget:
    start = time.perf_counter()
    model.learn(min(chunk, steps - model.num_timesteps), reset_num_timesteps=False)
    returns = evaluate(model, task, eval_episodes)
    wall += time.perf_counter() - start
    row = {"step": model.num_timesteps, "eval_mean": f"{returns.mean():.2f}",
           "eval_std": f"{returns.std():.2f}", "eval_min": f"{returns.min():.2f}",
           "wall_seconds": f"{wall:.0f}"}
    if returns.mean() > best:
      best = returns.mean()
      _replace_atomically(model.save, run_dir / "best.zip")
    _replace_atomically(model.save_replay_buffer, replay_path)
    _replace_atomically(model.save, model_path)  # After the buffer: the model names the step.
    _append_row(curve_path, row)
    print(f"{task} step {row['step']}: eval {row['eval_mean']} ± {row['eval_std']} "
          f"(min {row['eval_min']}), {wall:.0f} s", flush=True)
  return {"steps": model.num_timesteps, "best_eval": float(best)}


def load_actor(run_dir, checkpoint: str = "best"):
  """(act(observation [obs_dim]) -> action, info, task) of a SAC expert directory's checkpoint
  (`best`, `latest` or a path)."""
  sb3 = _sb3()
  run_dir = pathlib.Path(run_dir)
  path = run_dir / ("best.zip" if checkpoint == "best" else "model.zip")
  if checkpoint not in ("best", "latest"):
    path = pathlib.Path(checkpoint)
  if not path.is_file():
    raise UserError(f"{path}: no such SAC checkpoint")
  model = sb3.SAC.load(path, device="cpu")
  spec = json.loads((run_dir / "expert.json").read_text())
  rows = list(csv.DictReader(open(run_dir / "curve.csv", newline="")))
  step = (max(rows, key=lambda r: float(r["eval_mean"])) if path.name == "best.zip"
          else rows[-1])["step"]
  info = {"learner": spec["learner"], "learner_version": spec["learner_version"],
          "hyperparameters": spec["hyperparameters"], "training_seed": spec["seed"],
          "checkpoint": str(path), "step": int(step)}
  return (lambda obs: model.predict(obs, deterministic=True)[0]), info, spec["task"]


def is_sac_expert(run_dir) -> bool:
  path = pathlib.Path(run_dir) / "expert.json"
  return path.is_file() and json.loads(path.read_text()).get("learner") == "sac"
