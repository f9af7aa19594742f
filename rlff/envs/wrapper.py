"""Base dm_env wrapper: forwards everything to the wrapped environment.

Wrappers compose (Acme style) instead of subclassing the suite environment. Attributes a wrapper
does not define are looked up on the inner environment, so `env.physics` or `env.reseed` reach
through any stack (the sparse wrapper's `dense_reward` too). Steps are dm_env's `TimeStep`s.
`save`/`restore` (rlff.saveable) carry the exact environment state through checkpoints: each
wrapper adds its own fields to the inner environment's state.
"""

import dm_env


class EnvironmentWrapper(dm_env.Environment):
  """Forwards the dm_env interface and unknown attributes to `self.environment`."""

  def __init__(self, environment: dm_env.Environment):
    self.environment = environment

  def __getattr__(self, name):
    if name == "environment":  # Not set yet (e.g. during unpickling): avoid infinite recursion.
      raise AttributeError(name)
    return getattr(self.environment, name)

  def reset(self) -> dm_env.TimeStep:
    return self.environment.reset()

  def step(self, action) -> dm_env.TimeStep:
    return self.environment.step(action)

  def observation_spec(self):
    return self.environment.observation_spec()

  def action_spec(self):
    return self.environment.action_spec()

  def reward_spec(self):
    return self.environment.reward_spec()

  def discount_spec(self):
    return self.environment.discount_spec()

  def save(self) -> dict:
    return {"inner": self.environment.save()}

  def restore(self, state: dict) -> None:
    self.environment.restore(state["inner"])

  def close(self):
    return self.environment.close()
