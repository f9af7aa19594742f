"""The paper's suite tasks' observations and rewards as array operations over a batch.

Each port reads the MjData arrays it names (`fields`), gathered for B environments into arrays
of shape [B, ...], and computes what dm_control's task computes from one physics: the
observation, flattened in the order of the task's observation spec, and the reward, with the
suite's own `rewards.tolerance` (it takes arrays) and constants. tests/envs/batched/test_suite.py
checks every port against dm_control's environments along random-action episodes.

A port is chosen by the task's class; a task it does not cover (e.g. humanoid's pure-state
variant) has no port and keeps the one-by-one path.
"""

import math

import numpy as np

from rlff.envs import private

_INF = float("inf")
# Column of a named xmat entry (row-major 3x3): xx xy xz yx yy yz zx zy zz.
_XX, _XZ, _ZX, _ZY, _ZZ = 0, 2, 6, 7, 8


def _tolerance_of_scalars(x: np.ndarray, bounds: tuple, margin: float,
                          value_at_margin: float = 0.1) -> np.ndarray:
  """dm_control's rewards.tolerance(x_i, bounds, margin) with its default gaussian sigmoid, for
  each x_i as dm_control computes it on one number. There `(x * scale)**2` squares a numpy
  scalar with the C library's pow, which now and then differs in the last bit from the
  multiplication the array path does; math.pow is that same pow. The rest is the suite's
  formula: exp is the same ufunc loop for a scalar and for an array."""
  lower, upper = bounds
  in_bounds = np.logical_and(lower <= x, x <= upper)
  distance = np.where(x < lower, lower - x, x - upper) / margin
  scaled = (distance * np.sqrt(-2 * np.log(value_at_margin))).tolist()
  value = np.exp(-0.5 * np.array([math.pow(v, 2) for v in scaled]))
  return np.where(in_bounds, 1.0, value)


def _row_means(x: np.ndarray) -> np.ndarray:
  """Each row's mean as numpy takes a 1-D array's: a reduction along an axis of a 2-D array
  may add in another order and differ from dm_control's scalar path in the last bit."""
  return np.array([row.mean() for row in x])


def _body(physics, name: str) -> int:
  return physics.model.name2id(name, "body")


def _sensor(physics, name: str) -> int:
  """Index in sensordata of the first entry of the named sensor."""
  return int(physics.model.sensor_adr[physics.model.name2id(name, "sensor")])


class _SuitePort:
  """What every suite port shares: the suite's reward helpers, nothing to remember before a
  step (`before`), no termination (only the time limit ends these tasks' episodes)."""

  def __init__(self):
    from dm_control.utils import rewards
    self.rewards = rewards

  def before(self, g: dict):
    del g

  def terminated(self, g: dict) -> np.ndarray:
    return np.zeros(next(iter(g.values())).shape[0], bool)


class Walker(_SuitePort):
  """dm_control.suite.walker.PlanarWalker (stand, walk, run)."""
  fields = ("xmat", "xpos", "qvel", "sensordata")
  keys = ("orientations", "height", "velocity")

  def __init__(self, physics, task):
    super().__init__()
    from dm_control.suite import walker
    self.stand_height = private.suite_constant(walker, "STAND_HEIGHT")
    self.speed = private.task_setting(task, "move_speed")
    self.torso, self.velocity = _body(physics, "torso"), _sensor(physics, "torso_subtreelinvel")

  def observe(self, g: dict) -> np.ndarray:
    n = g["xmat"].shape[0]
    return np.concatenate([g["xmat"][:, 1:][:, :, [_XX, _XZ]].reshape(n, -1),
                           g["xpos"][:, self.torso, 2:3], g["qvel"]], axis=1)

  def reward(self, g: dict, before, actions) -> np.ndarray:
    del before, actions
    rewards = self.rewards
    standing = _tolerance_of_scalars(g["xpos"][:, self.torso, 2],
                                     bounds=(self.stand_height, _INF), margin=self.stand_height / 2)
    upright = (1 + g["xmat"][:, self.torso, _ZZ]) / 2
    stand_reward = (3 * standing + upright) / 4
    if self.speed == 0:
      return stand_reward
    move_reward = rewards.tolerance(g["sensordata"][:, self.velocity],
                                    bounds=(self.speed, _INF), margin=self.speed / 2,
                                    value_at_margin=0.5, sigmoid="linear")
    return stand_reward * (5 * move_reward + 1) / 6


class Cheetah(_SuitePort):
  """dm_control.suite.cheetah.Cheetah (run)."""
  fields = ("qpos", "qvel", "sensordata")
  keys = ("position", "velocity")

  def __init__(self, physics, task):
    super().__init__()
    del task
    from dm_control.suite import cheetah
    self.run_speed = private.suite_constant(cheetah, "RUN_SPEED")
    self.velocity = _sensor(physics, "torso_subtreelinvel")

  def observe(self, g: dict) -> np.ndarray:
    return np.concatenate([g["qpos"][:, 1:], g["qvel"]], axis=1)

  def reward(self, g: dict, before, actions) -> np.ndarray:
    del before, actions
    rewards = self.rewards
    return rewards.tolerance(g["sensordata"][:, self.velocity], bounds=(self.run_speed, _INF),
                             margin=self.run_speed, value_at_margin=0, sigmoid="linear")


class Hopper(_SuitePort):
  """dm_control.suite.hopper.Hopper (stand, hop)."""
  fields = ("qpos", "qvel", "xipos", "sensordata", "ctrl")
  keys = ("position", "velocity", "touch")

  def __init__(self, physics, task):
    super().__init__()
    from dm_control.suite import hopper
    self.stand_height = private.suite_constant(hopper, "STAND_HEIGHT")
    self.hop_speed = private.suite_constant(hopper, "HOP_SPEED")
    self.hopping = private.task_setting(task, "hopping")
    self.torso, self.foot = _body(physics, "torso"), _body(physics, "foot")
    self.velocity = _sensor(physics, "torso_subtreelinvel")
    self.touch = [_sensor(physics, "touch_toe"), _sensor(physics, "touch_heel")]

  def observe(self, g: dict) -> np.ndarray:
    return np.concatenate([g["qpos"][:, 1:], g["qvel"],
                           np.log1p(g["sensordata"][:, self.touch])], axis=1)

  def reward(self, g: dict, before, actions) -> np.ndarray:
    del before, actions
    rewards = self.rewards
    height = g["xipos"][:, self.torso, 2] - g["xipos"][:, self.foot, 2]
    standing = rewards.tolerance(height, (self.stand_height, 2))
    if self.hopping:
      hopping = rewards.tolerance(g["sensordata"][:, self.velocity], bounds=(self.hop_speed, _INF),
                                  margin=self.hop_speed / 2, value_at_margin=0.5,
                                  sigmoid="linear")
      return standing * hopping
    small_control = rewards.tolerance(g["ctrl"], margin=1, value_at_margin=0,
                                      sigmoid="quadratic")
    return standing * (_row_means(small_control) + 4) / 5


class Humanoid(_SuitePort):
  """dm_control.suite.humanoid.Humanoid (stand, walk, run; not the pure-state variant)."""
  fields = ("qpos", "qvel", "xpos", "xmat", "sensordata", "ctrl")
  keys = ("joint_angles", "head_height", "extremities", "torso_vertical", "com_velocity",
          "velocity")

  def __init__(self, physics, task):
    super().__init__()
    from dm_control.suite import humanoid
    if private.task_setting(task, "pure_state"):
      raise NotImplementedError("humanoid's pure-state observations have no port")
    self.stand_height = private.suite_constant(humanoid, "STAND_HEIGHT")
    self.speed = private.task_setting(task, "move_speed")
    self.torso, self.head = _body(physics, "torso"), _body(physics, "head")
    self.limbs = [_body(physics, side + limb) for side in ("left_", "right_")
                  for limb in ("hand", "foot")]
    self.com_velocity = _sensor(physics, "torso_subtreelinvel")

  def observe(self, g: dict) -> np.ndarray:
    n = g["xpos"].shape[0]
    frame = g["xmat"][:, self.torso].reshape(n, 3, 3)
    to_limbs = g["xpos"][:, self.limbs] - g["xpos"][:, self.torso, None]  # [B, 4, 3]
    extremities = np.matmul(to_limbs, frame).reshape(n, -1)  # Each row: (limb - torso) . frame.
    return np.concatenate([
        g["qpos"][:, 7:], g["xpos"][:, self.head, 2:3], extremities,
        g["xmat"][:, self.torso, [_ZX, _ZY, _ZZ]],
        g["sensordata"][:, self.com_velocity:self.com_velocity + 3], g["qvel"]], axis=1)

  def reward(self, g: dict, before, actions) -> np.ndarray:
    del before, actions
    rewards = self.rewards
    standing = _tolerance_of_scalars(g["xpos"][:, self.head, 2],
                                     bounds=(self.stand_height, _INF), margin=self.stand_height / 4)
    upright = rewards.tolerance(g["xmat"][:, self.torso, _ZZ], bounds=(0.9, _INF),
                                sigmoid="linear", margin=1.9, value_at_margin=0)
    stand_reward = standing * upright
    small_control = rewards.tolerance(g["ctrl"], margin=1, value_at_margin=0,
                                      sigmoid="quadratic")
    small_control = (4 + _row_means(small_control)) / 5
    horizontal = g["sensordata"][:, self.com_velocity:self.com_velocity + 2]
    if self.speed == 0:
      dont_move = _row_means(rewards.tolerance(horizontal, margin=2))
      return small_control * stand_reward * dont_move
    # One norm per environment: numpy's norm of a 2-vector is a dot product (possibly fused
    # multiply-adds), and a batched formula would differ from it in the last bit.
    speed = np.array([np.linalg.norm(v) for v in horizontal])
    move = rewards.tolerance(speed, bounds=(self.speed, _INF),
                             margin=self.speed, value_at_margin=0, sigmoid="linear")
    move = (5 * move + 1) / 6
    return small_control * stand_reward * move


def port_for(task):
  """The port class of a dm_control task object, or None."""
  from dm_control.suite import cheetah, hopper, humanoid, walker
  ports = {walker.PlanarWalker: Walker, cheetah.Cheetah: Cheetah, hopper.Hopper: Hopper,
           humanoid.Humanoid: Humanoid}
  return ports.get(type(task))
