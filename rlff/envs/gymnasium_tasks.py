"""Gymnasium's MuJoCo tasks (the paper's benchmark: HalfCheetah-v5, Hopper-v5, Walker2d-v5,
Humanoid-v5, and any other Gymnasium MuJoCo id) as dm_env environments, beside the suite.

Semantics (the README's "The two benchmarks"): `terminated` (the robot fell) is LAST with
discount 0, `truncated` (the 1000-step time limit) LAST with discount 1. The observation is a
dict with one key, "observation", so the flattening wrapper and demonstration layouts treat
both families alike. After a LAST step the next `step` resets, as dm_control's environments
do. `terminate_when_unhealthy=False` turns termination off for the tasks that have it (the
control of the termination experiment). Gymnasium is imported lazily: suite-only users never
need it (`pip install -e .[gym]`).
"""

import inspect
import math
import re

import dm_env
import numpy as np
from dm_env import specs

from rlff.envs import private
from rlff.errors import UserError

PAPER_TASKS = ("HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Humanoid-v5")
_ID = re.compile(r"^[A-Z][A-Za-z0-9]*-v\d+$")


def looks_like_gymnasium(name) -> bool:
  """Gymnasium ids are CamelCase-vN; suite tasks are lower-case domain-task."""
  return isinstance(name, str) and bool(_ID.match(name))


def _gymnasium():
  try:
    import gymnasium
  except ImportError:
    raise UserError("Gymnasium tasks need gymnasium[mujoco]: pip install -e .[gym]") from None
  return gymnasium


def all_tasks() -> list[str]:
  """Every registered Gymnasium id whose environment is a MuJoCo one."""
  registry = _gymnasium().envs.registry
  return sorted(name for name, spec in registry.items()
                if "mujoco" in str(spec.entry_point) and looks_like_gymnasium(name))


def check_task(name: str) -> None:
  tasks = all_tasks()
  if name not in tasks:
    raise UserError(f"unknown Gymnasium MuJoCo task {name!r}; expected one of "
                    + ", ".join(tasks))


def _time_limit(env):
  gymnasium = _gymnasium()
  while env is not None:
    if isinstance(env, gymnasium.wrappers.TimeLimit):
      return env
    env = getattr(env, "env", None)
  return None


class GymnasiumEnvironment(dm_env.Environment):
  """One Gymnasium MuJoCo task with dm_env's interface and an exact, restorable state."""

  def __init__(self, name: str, seed: int, terminate_when_unhealthy: bool = True):
    check_task(name)
    gymnasium = _gymnasium()
    self.name = name
    spec = gymnasium.spec(name)
    kwargs = {}
    env_class = gymnasium.envs.registration.load_env_creator(spec.entry_point)
    if "terminate_when_unhealthy" in inspect.signature(env_class.__init__).parameters:
      kwargs["terminate_when_unhealthy"] = terminate_when_unhealthy
    self.env = gymnasium.make(name, disable_env_checker=True, **kwargs)
    self.time_limit = _time_limit(self.env)  # Gymnasium's TimeLimit wrapper (or None).
    self._seed = seed  # Seeds the next reset (the first, or the one after reseed()).
    self._reset_next_step = True
    self.forward_reward = math.nan  # The latest step's forward term (not state).
    space = self.env.action_space
    self._action_spec = specs.BoundedArray(space.shape, np.float32, space.low, space.high,
                                           name="action")
    size = self.env.observation_space.shape[0]
    self._observation_spec = {"observation": specs.Array((size,), np.float64)}

  @property
  def physics(self):
    """The MuJoCo (model, data) pair, for rendering and state."""
    return self.env.unwrapped

  def render(self, height: int, width: int, camera_id: int = -1) -> np.ndarray:
    """An RGB frame [H, W, 3] of the current state (needs MUJOCO_GL=egl or osmesa)."""
    import mujoco
    u = self.env.unwrapped
    if getattr(self, "_renderer", None) is None or self._renderer.height != height:
      self._renderer = mujoco.Renderer(u.model, height, width)
    self._renderer.update_scene(u.data, camera=camera_id)
    return self._renderer.render()

  def reseed(self, seed: int) -> None:
    self._seed = seed

  def reset(self) -> dm_env.TimeStep:
    observation, _ = self.env.reset(seed=self._seed)
    self._seed = None  # Later resets continue the environment's own RNG.
    self._reset_next_step = False
    self.forward_reward = math.nan
    return dm_env.restart({"observation": np.asarray(observation, np.float64)})

  def step(self, action) -> dm_env.TimeStep:
    if self._reset_next_step:
      return self.reset()
    observation, reward, terminated, truncated, info = self.env.step(np.asarray(action))
    # The reward's forward term, read after a step as the sparse wrapper's dense reward is:
    # what tells walking from standing on a task that pays every step alive.
    self.forward_reward = float(info.get("reward_forward", math.nan))
    observation = {"observation": np.asarray(observation, np.float64)}
    if terminated or truncated:
      self._reset_next_step = True
      return (dm_env.termination(float(reward), observation) if terminated
              else dm_env.truncation(float(reward), observation))
    return dm_env.transition(float(reward), observation)

  def observation_spec(self):
    return self._observation_spec

  def action_spec(self):
    return self._action_spec

  def save(self) -> dict:
    import mujoco
    u = self.env.unwrapped
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(u.model, kind), np.float64)
    mujoco.mj_getState(u.model, u.data, state, kind)
    rng = u.np_random.bit_generator.state
    return {"physics": state, "elapsed_steps": private.elapsed_steps(self.time_limit),
            "reset_next_step": self._reset_next_step,
            "seed": -1 if self._seed is None else int(self._seed),
            # PCG64's 128-bit words as text: checkpoints and Ray carry them unchanged.
            "rng": {"state": str(rng["state"]["state"]), "inc": str(rng["state"]["inc"]),
                    "has_uint32": int(rng["has_uint32"]), "uinteger": int(rng["uinteger"]),
                    "bit_generator": rng["bit_generator"]}}

  def restore(self, state: dict) -> None:
    import mujoco
    u = self.env.unwrapped
    if self._seed is not None:  # Never reset: the wrappers must know the episode has begun.
      self.env.reset(seed=0)
    mujoco.mj_setState(u.model, u.data, np.asarray(state["physics"]),
                       mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(u.model, u.data)
    private.set_elapsed_steps(self.time_limit, int(state["elapsed_steps"]))
    self._reset_next_step = bool(state["reset_next_step"])
    self._seed = None if int(state["seed"]) < 0 else int(state["seed"])
    rng = state["rng"]
    u.np_random.bit_generator.state = {
        "bit_generator": rng["bit_generator"],
        "state": {"state": int(rng["state"]), "inc": int(rng["inc"])},
        "has_uint32": int(rng["has_uint32"]), "uinteger": int(rng["uinteger"])}

  def close(self):
    self.env.close()
