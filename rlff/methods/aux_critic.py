"""V_aux(s): a method's own value network, trained on the returns of a reward that leaves out
the method's advantage term (rlff: r + lambda1 log D), so that advantage is unbiased.

Why not the agent's critic: its targets are returns of the full shaped reward r', sigmoid term
included, so an advantage of r + lambda1 log D over it is short by that term's mean at every
step, and, because GAE is cut at the end of each unroll, short by an amount that depends on the
step's position in the unroll (tests/methods/test_aux_critic.py shows both).

It sees the agent's normalized observations and is fitted like PPO's critic: the same epochs
and minibatches, on GAE(lambda) targets computed with its values before the fit. With
`normalize_targets` it regresses the targets standardized by their running mean and std (and
answers in the targets' units): unnormalized returns of the environment's units leave it
behind the targets, and the advantages read from it drift positive (RESULTS).
"""

import numpy as np
import torch
from torch import nn

from rlff.agent import adam_step, ppo
from rlff.agent.networks import mlp


def loss(net: nn.Module, norm_obs: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
  """L = E[(V_aux(s) - target)^2 / 2] on one minibatch."""
  return 0.5 * (net(norm_obs).squeeze(-1) - targets).square().mean()


class AuxCritic:
  """`loss_step` makes the optimizer's step on `loss` (rlff.agent.adam_step.eager, or the
  build's compiled one); its minibatches are all of one size."""

  def __init__(self, obs_dim: int, hidden, activation: str, learning_rate: float, epochs: int,
               num_minibatches: int, max_grad_norm: float, seed: int,
               normalize_targets: bool = False, loss_step=adam_step.eager):
    self.net = mlp([obs_dim, *hidden, 1], activation, out_gain=1.0)
    self.targets = ppo.RunningMoments() if normalize_targets else None
    # Fused, as the learner's: one ATen kernel whose sqrt is IEEE's on every processor.
    self.optimizer = torch.optim.Adam(self.net.parameters(), lr=learning_rate, eps=1e-5,
                                      fused=True)
    self.epochs, self.num_minibatches = epochs, num_minibatches
    self._step = loss_step(loss, max_grad_norm)
    self.generator = torch.Generator().manual_seed(seed + 29)

  @torch.no_grad()
  def values(self, norm_obs: torch.Tensor) -> np.ndarray:
    values = self.net(norm_obs).squeeze(-1).numpy().astype(np.float64)
    if self.targets is not None:
      values = values * self.targets.std + self.targets.mean
    return values

  def fit(self, norm_obs: torch.Tensor, targets: np.ndarray) -> float:
    """Minibatch regression of V_aux(s) on `targets` (standardized with `normalize_targets`,
    after their statistics absorb these); returns the mean loss."""
    targets = np.asarray(targets, np.float64)
    if self.targets is not None:
      self.targets.add(targets)
      targets = (targets - self.targets.mean) / self.targets.std
    targets = torch.from_numpy(targets.astype(np.float32))
    n = norm_obs.shape[0]
    size = max(1, n // self.num_minibatches)
    losses = []
    for _ in range(self.epochs):
      order = torch.randperm(n, generator=self.generator)
      for k in range(self.num_minibatches):
        index = order[k * size:(k + 1) * size]
        losses.append(self._step(self.net, self.optimizer, norm_obs[index], targets[index]))
    return torch.stack(losses).mean().item()

  def save(self) -> dict:
    return {"net": self.net.state_dict(), "optimizer": self.optimizer.state_dict(),
            "generator": self.generator.get_state(),
            "targets": self.targets.save() if self.targets is not None else None}

  def restore(self, state: dict) -> None:
    self.net.load_state_dict(state["net"])
    self.optimizer.load_state_dict(state["optimizer"])
    self.generator.set_state(state["generator"])
    if self.targets is not None:
      self.targets.restore(state["targets"])
