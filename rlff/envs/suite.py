"""Loading dm_control suite tasks by `domain-task` name, with exact state capture.

dm_control is imported lazily so that config validation and file tools stay fast. Rendering is
off unless the user chose a backend with MUJOCO_GL (launch/render.py does).
"""

import contextlib
import logging as std_logging
import os
import threading

import numpy as np
from absl import logging

from rlff.envs import private
from rlff.envs.wrapper import EnvironmentWrapper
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
    from dm_control import suite
  _compile_each_model_once()
  return suite


_MODELS = {}  # (MJCF text, assets) -> the compiled model every later Physics copies.
_MODELS_LOCK = threading.Lock()


def _compile_each_model_once() -> None:
  """Every suite task builds its Physics from its MJCF text (Physics.from_xml_string), and
  compiling it (its textures among it) is most of the time a task takes to load, paid
  again by each of a run's environments and by every run of a process. The first compile of
  each text is kept; every Physics after it gets a copy (mj_copyModel: the same model to the
  bit, its own to change), and from_model builds it as from_xml_string would."""
  from dm_control.mujoco import engine, wrapper
  if getattr(engine.Physics.from_xml_string, "rlff_compiled_once", False):
    return

  def from_xml_string(cls, xml_string, assets=None):
    key = (xml_string, tuple(sorted((assets or {}).items())))
    with _MODELS_LOCK:
      if key not in _MODELS:
        _MODELS[key] = wrapper.MjModel.from_xml_string(xml_string, assets=assets)
      model = _MODELS[key].copy()
    return cls.from_model(model)
  from_xml_string.rlff_compiled_once = True
  engine.Physics.from_xml_string = classmethod(from_xml_string)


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


def load_dm_control(name: str, seed: int):
  """The task exactly as dm_control builds it (the baseline rlff's environment is checked and
  benchmarked against)."""
  domain, task = parse_task(name)
  with _quiet(std_logging.ERROR):  # MuJoCo's deprecation notes on the suite's own models.
    return _suite().load(domain, task, task_kwargs={"random": seed})


class SuiteEnvironment(EnvironmentWrapper):
  """A dm_control suite task whose full state (physics, step count, task RNG) can be saved.

  The state includes MuJoCo's full integration state (warm start included), so an environment
  restored mid-episode continues bit for bit; that is what makes resumed runs exact.
  """

  def __init__(self, name: str, seed: int):
    self.name = name
    super().__init__(load_dm_control(name, seed))
    from rlff.envs import named_index
    named_index.memoize(self.environment.physics)  # Same values, fewer name lookups.

  def render(self, height: int, width: int, camera_id: int = 0) -> np.ndarray:
    """An RGB frame [H, W, 3] of the current state (needs MUJOCO_GL=egl or osmesa)."""
    return self.environment.physics.render(height, width, camera_id=camera_id)

  def reseed(self, seed: int) -> None:
    """Reseeds the task's RNG in place: the next reset is the one a fresh `seed` env makes,
    without recompiling the model."""
    self.environment.task.random.seed(seed)

  def save(self) -> dict:
    import mujoco
    physics = self.environment.physics
    model, data = physics.model.ptr, physics.data.ptr
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec), np.float64)
    mujoco.mj_getState(model, data, state, spec)
    rng = self.environment.task.random.get_state()
    return {
        "physics": state,
        "step_count": private.step_count(self.environment),
        "reset_next_step": private.reset_next_step(self.environment),
        "rng": {"key": rng[1], "pos": rng[2], "has_gauss": rng[3], "gauss": rng[4]},
    }

  def restore(self, state: dict) -> None:
    import mujoco
    physics = self.environment.physics
    mujoco.mj_setState(physics.model.ptr, physics.data.ptr, np.asarray(state["physics"]),
                       mujoco.mjtState.mjSTATE_INTEGRATION)
    physics.forward()
    private.set_step_count(self.environment, int(state["step_count"]))
    private.set_reset_next_step(self.environment, bool(state["reset_next_step"]))
    rng = state["rng"]
    self.environment.task.random.set_state(
        ("MT19937", np.asarray(rng["key"], np.uint32), int(rng["pos"]), int(rng["has_gauss"]),
         float(rng["gauss"])))


def load(name: str, seed: int) -> SuiteEnvironment:
  return SuiteEnvironment(name, seed)
