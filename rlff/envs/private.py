"""The one adapter to dm_control's and Gymnasium's private attributes.

rlff reads and writes a few things these libraries keep private: the step counters a
checkpoint must hold to resume mid-episode, the constants and settings a batched port needs to
compute a task's reward as the task does, the warning counters dm_control raises PhysicsError
on, the named-index cache. Every such access is a function here, so a library release that
renames one breaks one file (and tests/envs/test_private.py names it), and nothing else in rlff
touches a private attribute of theirs.
"""

import numpy as np

# --- dm_control: rl.control.Environment and mujoco.Physics. ---


def step_count(control) -> int:
  return control._step_count


def set_step_count(control, count: int) -> None:
  control._step_count = count


def reset_next_step(control) -> bool:
  return control._reset_next_step


def set_reset_next_step(control, value: bool) -> None:
  control._reset_next_step = value


def substeps(control) -> int:
  """Physics steps per environment step (the control timestep over the physics timestep)."""
  return control._n_sub_steps


def step_limit(control) -> float:
  return control._step_limit


def warning_counts(physics) -> np.ndarray:
  """MuJoCo's warning counters as dm_control keeps them (a view, live)."""
  return physics._warnings


def set_named(physics, value) -> None:
  """Replaces the named-index views `physics.named` returns (its backing field)."""
  physics._named = value


def indexer_field(indexer):
  return indexer._field


def convert_key(indexer, key):
  return indexer._convert_key(key)


def suite_constant(module, name: str):
  """A suite task module's constant by its name without the underscore, as in
  `suite_constant(walker, "STAND_HEIGHT")`."""
  return getattr(module, f"_{name}")


def task_setting(task, name: str):
  """A suite task's setting by its name without the underscore, as in
  `task_setting(walker_task, "move_speed")`."""
  return getattr(task, f"_{name}")


# --- Gymnasium: wrappers.TimeLimit and the MuJoCo environments. ---


def elapsed_steps(limit) -> int:
  return int(limit._elapsed_steps or 0)


def set_elapsed_steps(limit, count: int) -> None:
  limit._elapsed_steps = count


def max_episode_steps(limit) -> int:
  return limit._max_episode_steps


def gym_setting(env, name: str, default=None):
  """A MuJoCo environment's constructor setting by its name without the underscore, as in
  `gym_setting(env, "ctrl_cost_weight")`."""
  return getattr(env, f"_{name}", default)


def gym_observation(env) -> np.ndarray:
  return env._get_obs()
