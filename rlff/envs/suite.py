"""Loading dm_control suite tasks by `domain-task` name, with exact state capture.

dm_control is imported lazily so that config validation and file tools stay fast. Rendering is
off unless the user chose a backend with MUJOCO_GL (launch/render.py does).
"""

import contextlib
import logging as std_logging
import os

import dm_env
import numpy as np
from absl import logging

from rlff.errors import UserError

PAPER_TASKS = ("cheetah-run", "hopper-hop", "humanoid-walk", "walker-walk")


@contextlib.contextmanager
def _quiet(level: int):
  """Raises the absl logger's threshold for a moment. The logger, not absl's --verbosity
  flag: setting the flag before flags are parsed would silence the run's own progress."""
  logger = logging.get_absl_logger()
  previous = logger.level
  logger.setLevel(max(level, previous))
  try:
    yield
  finally:
    logger.setLevel(previous)


def _suite():
  os.environ.setdefault("MUJOCO_GL", "disable")
  with _quiet(std_logging.WARNING):  # dm_control logs its renderer choice at import.
    from dm_control import suite  # pylint: disable=g-import-not-at-top
  return suite


def all_tasks() -> list[str]:
  return sorted(f"{d}-{t}" for d, t in _suite().ALL_TASKS)


def parse_task(name: str) -> tuple[str, str]:
  """'walker-walk' -> ('walker', 'walk'); unknown names are a UserError listing the choices."""
  tasks = all_tasks()
  if not isinstance(name, str) or name not in tasks:
    raise UserError(f"unknown task {name!r}; expected one of the dm_control suite tasks: "
                    + ", ".join(tasks))
  domain, task = name.split("-", 1)
  return domain, task


class SuiteEnvironment(dm_env.Environment):
  """A dm_control suite task whose full state (physics, step count, task RNG) can be saved.

  The state includes MuJoCo's full integration state (warm start included), so an environment
  restored mid-episode continues bit for bit; that is what makes resumed runs exact.
  """

  def __init__(self, name: str, seed: int):
    domain, task = parse_task(name)
    self.name = name
    suite = _suite()
    with _quiet(std_logging.ERROR):  # MuJoCo's deprecation notes on the suite's own models.
      self._env = suite.load(domain, task, task_kwargs={"random": seed})

  def reseed(self, seed: int) -> None:
    """Reseeds the task's RNG in place: the next reset is the one a fresh `seed` env makes,
    without recompiling the model."""
    self._env.task.random.seed(seed)

  @property
  def physics(self):
    return self._env.physics

  @property
  def task(self):
    return self._env.task

  def reset(self):
    return self._env.reset()

  def step(self, action):
    return self._env.step(action)

  def observation_spec(self):
    return self._env.observation_spec()

  def action_spec(self):
    return self._env.action_spec()

  def reward_spec(self):
    return self._env.reward_spec()

  def discount_spec(self):
    return self._env.discount_spec()

  def get_state(self) -> dict:
    import mujoco  # pylint: disable=g-import-not-at-top
    physics = self._env.physics
    model, data = physics.model.ptr, physics.data.ptr
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec), np.float64)
    mujoco.mj_getState(model, data, state, spec)
    rng = self._env.task.random.get_state()
    return {
        "physics": state,
        "step_count": self._env._step_count,  # pylint: disable=protected-access
        "reset_next_step": self._env._reset_next_step,  # pylint: disable=protected-access
        "rng": {"key": rng[1], "pos": rng[2], "has_gauss": rng[3], "gauss": rng[4]},
    }

  def set_state(self, state: dict) -> None:
    import mujoco  # pylint: disable=g-import-not-at-top
    physics = self._env.physics
    mujoco.mj_setState(physics.model.ptr, physics.data.ptr, np.asarray(state["physics"]),
                       mujoco.mjtState.mjSTATE_INTEGRATION)
    physics.forward()
    self._env._step_count = int(state["step_count"])  # pylint: disable=protected-access
    self._env._reset_next_step = bool(state["reset_next_step"])  # pylint: disable=protected-access
    rng = state["rng"]
    self._env.task.random.set_state(("MT19937", np.asarray(rng["key"], np.uint32), int(rng["pos"]),
                                     int(rng["has_gauss"]), float(rng["gauss"])))

  def close(self):
    self._env.close()


def load(name: str, seed: int) -> SuiteEnvironment:
  return SuiteEnvironment(name, seed)
