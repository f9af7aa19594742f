"""A small learned function of a step, f(s, a) (an MLP on the normalized observation and the
executed action): what ircr and rrd fit on finished episodes and apply to the current batch."""

import numpy as np
import torch
from torch import nn

from rlff.agent import adam_step
from rlff.agent.networks import mlp


def of(net: nn.Module, norm_obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
  """f(s, a) by the network `net`: what a loss takes, so that a step can swap its weights."""
  return net(torch.cat([norm_obs, action], dim=-1)).squeeze(-1)


class StepModel:
  """`loss_step` makes the optimizer's steps (rlff.agent.adam_step.eager, or the build's
  compiled one) on a loss(net, *inputs) written with `of`."""

  def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], learning_rate: float,
               seed: int, loss_step=adam_step.eager):
    self.loss_step = loss_step
    self.net = mlp([obs_dim + act_dim, *hidden, 1], "tanh", out_gain=1.0)
    # Fused, as the learner's and D's: one ATen kernel whose sqrt is IEEE's on every processor
    # (the default multi-tensor Adam's last bits differ between Intel and AMD).
    self.optimizer = torch.optim.Adam(self.net.parameters(), lr=learning_rate, fused=True)
    self.generator = torch.Generator().manual_seed(int(seed) * 104729 + 5)
    self.rng = np.random.default_rng([int(seed), 31])

  def __call__(self, norm_obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    return of(self.net, norm_obs, action)

  def predict(self, norm_obs: torch.Tensor, action: torch.Tensor) -> np.ndarray:
    with torch.no_grad():
      return self(norm_obs, action).numpy().astype(np.float64)

  def on_batch(self, inputs) -> np.ndarray:
    """f(s, a) on the learner's batch (rlff.agent.learner.RewardInputs): its normalized
    observations and executed actions, [T, B]."""
    with torch.no_grad():
      obs = inputs.normalize(inputs.observation.reshape(-1, inputs.observation.shape[-1]))
    act = torch.from_numpy(inputs.rollout.executed_action).reshape(obs.shape[0], -1)
    return self.predict(obs, act).reshape(inputs.rollout.reward.shape)

  def stepper(self, loss):
    """A step on `loss`: called with the loss's inputs, it returns the loss as a float."""
    step = self.loss_step(loss)
    return lambda *inputs: float(step(self.net, self.optimizer, *inputs))

  def save(self) -> dict:
    return {"net": self.net.state_dict(), "optimizer": self.optimizer.state_dict(),
            "generator": self.generator.get_state(), "rng": self.rng.bit_generator.state}

  def restore(self, state: dict) -> None:
    self.net.load_state_dict(state["net"])
    self.optimizer.load_state_dict(state["optimizer"])
    self.generator.set_state(state["generator"])
    self.rng.bit_generator.state = state["rng"]
