"""Gymnasium's MuJoCo tasks' observations, rewards and terminations as array operations over a
batch (the v5 classes of HalfCheetah, Hopper, Walker2d and Humanoid).

Each port reads the MjData arrays it names, gathered for B environments, and computes what the
task's `step` computes from one: the observation, the reward (with the environment's own
weights and ranges, read from it) and whether the robot is unhealthy. Every sum is taken with
the numpy call the task makes, over the batch's last axis (a row is reduced as the task reduces
its one array) or with the task's einsum given a batch axis, so the values are the task's bit
for bit (tests/envs/batched/test_gym.py holds them to that on the machine it runs on).
"""

import numpy as np

from rlff.envs import private


class Planar:
  """HalfCheetah-v5, Hopper-v5, Walker2d-v5: forward velocity of the root's x, a control cost,
  and (Hopper, Walker2d) a healthy bonus and termination when unhealthy."""
  fields = ("qpos", "qvel")
  keys = ("observation",)

  def __init__(self, env, kind: str):
    setting = lambda name: private.gym_setting(env, name)
    self.kind, self.dt = kind, env.dt
    self.forward_weight = setting("forward_reward_weight")
    self.ctrl_weight = setting("ctrl_cost_weight")
    self.exclude_x = setting("exclude_current_positions_from_observation")
    self.healthy = kind != "half_cheetah"
    if self.healthy:
      self.healthy_reward = setting("healthy_reward")
      self.terminate = setting("terminate_when_unhealthy")
      self.z_range = setting("healthy_z_range")
      self.angle_range = setting("healthy_angle_range")
      self.state_range = setting("healthy_state_range")  # Hopper only.

  def before(self, g: dict) -> np.ndarray:
    return g["qpos"][:, 0].copy()

  def observe(self, g: dict) -> np.ndarray:
    position = g["qpos"][:, 1:] if self.exclude_x else g["qpos"]
    velocity = g["qvel"] if self.kind == "half_cheetah" else np.clip(g["qvel"], -10, 10)
    return np.concatenate([position, velocity], axis=1)

  def is_healthy(self, g: dict) -> np.ndarray:
    z, angle = g["qpos"][:, 1], g["qpos"][:, 2]
    healthy = ((self.z_range[0] < z) & (z < self.z_range[1])
               & (self.angle_range[0] < angle) & (angle < self.angle_range[1]))
    if self.state_range is not None:
      state = np.concatenate([g["qpos"], g["qvel"]], axis=1)[:, 2:]
      low, high = self.state_range
      healthy &= np.all((low < state) & (state < high), axis=1)
    return healthy

  def forward(self, g: dict, before) -> np.ndarray:
    """The forward term of the reward (the task's `reward_forward`)."""
    return self.forward_weight * ((g["qpos"][:, 0] - before) / self.dt)

  def reward(self, g: dict, before, actions) -> np.ndarray:
    forward = self.forward(g, before)
    # The action as the task gets it (float32): its squares are summed in float32 there too.
    ctrl_cost = self.ctrl_weight * np.sum(np.square(np.asarray(actions)), axis=1)
    if not self.healthy:
      return forward - ctrl_cost
    return (forward + self.is_healthy(g) * self.healthy_reward) - ctrl_cost

  def terminated(self, g: dict) -> np.ndarray:
    if not self.healthy or not self.terminate:
      return np.zeros(g["qpos"].shape[0], bool)
    return ~self.is_healthy(g)


class Humanoid:
  """Humanoid-v5: forward velocity of the centre of mass, a healthy bonus, control and contact
  costs, termination when the torso leaves the healthy height range."""
  fields = ("qpos", "qvel", "cinert", "cvel", "qfrc_actuator", "cfrc_ext", "xipos", "ctrl")
  keys = ("observation",)

  def __init__(self, env, kind: str):
    del kind
    setting = lambda name: private.gym_setting(env, name)
    self.dt, self.mass = env.dt, env.model.body_mass.copy()
    self.forward_weight = setting("forward_reward_weight")
    self.ctrl_weight = setting("ctrl_cost_weight")
    self.contact_weight = setting("contact_cost_weight")
    self.contact_range = setting("contact_cost_range")
    self.healthy_reward = setting("healthy_reward")
    self.terminate = setting("terminate_when_unhealthy")
    self.z_range = setting("healthy_z_range")
    self.exclude_xy = setting("exclude_current_positions_from_observation")
    self.include = [name for name, flag in (
        ("cinert", setting("include_cinert_in_observation")),
        ("cvel", setting("include_cvel_in_observation")),
        ("qfrc_actuator", setting("include_qfrc_actuator_in_observation")),
        ("cfrc_ext", setting("include_cfrc_ext_in_observation"))) if flag]

  def _mass_center(self, xipos: np.ndarray) -> np.ndarray:
    """gymnasium.envs.mujoco.humanoid_v5.mass_center (its einsum "b,bj->j"), over [B, bodies,
    3] in one call instead of one per environment: both run numpy's one inner loop over the 3
    coordinates and add the bodies in order, so the batch axis changes no sum's order on any
    processor."""
    return (np.einsum("b,nbj->nj", self.mass, xipos) / self.mass.sum())[:, 0:2]

  def before(self, g: dict) -> np.ndarray:
    return self._mass_center(g["xipos"])

  def observe(self, g: dict) -> np.ndarray:
    n = g["qpos"].shape[0]
    parts = [g["qpos"][:, 2:] if self.exclude_xy else g["qpos"], g["qvel"]]
    for name in self.include:
      parts.append(g[name][:, 6:] if name == "qfrc_actuator" else g[name][:, 1:].reshape(n, -1))
    return np.concatenate(parts, axis=1)

  def is_healthy(self, g: dict) -> np.ndarray:
    z = g["qpos"][:, 2]
    return (self.z_range[0] < z) & (z < self.z_range[1])

  def forward(self, g: dict, before) -> np.ndarray:
    """The forward term of the reward (the task's `reward_forward`)."""
    return self.forward_weight * ((self._mass_center(g["xipos"]) - before) / self.dt)[:, 0]

  def reward(self, g: dict, before, actions) -> np.ndarray:
    del actions  # Humanoid's control cost is on data.ctrl.
    rewards = self.forward(g, before) + self.is_healthy(g) * self.healthy_reward
    n = g["ctrl"].shape[0]
    ctrl_cost = self.ctrl_weight * np.sum(np.square(g["ctrl"]), axis=1)
    contact = self.contact_weight * np.sum(np.square(g["cfrc_ext"]).reshape(n, -1), axis=1)
    contact_cost = np.clip(contact, *self.contact_range)
    return rewards - (ctrl_cost + contact_cost)

  def terminated(self, g: dict) -> np.ndarray:
    if not self.terminate:
      return np.zeros(g["qpos"].shape[0], bool)
    return ~self.is_healthy(g)


def port_for(env):
  """The port of a Gymnasium MuJoCo environment (unwrapped), or None."""
  from gymnasium.envs.mujoco import half_cheetah_v5, hopper_v5, humanoid_v5, walker2d_v5
  ports = {half_cheetah_v5.HalfCheetahEnv: (Planar, "half_cheetah"),
           hopper_v5.HopperEnv: (Planar, "hopper"), walker2d_v5.Walker2dEnv: (Planar, "walker2d"),
           humanoid_v5.HumanoidEnv: (Humanoid, "humanoid")}
  found = ports.get(type(env))
  return None if found is None else found[0](env, found[1])
