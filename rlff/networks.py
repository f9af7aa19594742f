"""The agent's networks: observation normalizer, Gaussian policy, value function.

The normalizer lives inside the agent module (its statistics are buffers), so it is saved and
restored with the weights: a policy without its normalizer is a different policy.
"""

import math

import numpy as np
import torch
from torch import nn

ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}


def mlp(sizes: list[int], activation: str, out_gain: float) -> nn.Sequential:
  """Orthogonal init (gain sqrt 2 inside, `out_gain` on the last layer), zero biases."""
  layers = []
  for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:])):
    last = i == len(sizes) - 2
    linear = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(linear.weight, out_gain if last else math.sqrt(2))
    nn.init.zeros_(linear.bias)
    layers.append(linear)
    if not last:
      layers.append(ACTIVATIONS[activation]())
  return nn.Sequential(*layers)


class RunningNormalizer(nn.Module):
  """Running mean/variance of observations, applied as clip((x - mean) / std, +-clip).

  Statistics accumulate in float64 (parallel Welford: exact over millions of samples); forward
  uses float32 copies refreshed on each update, so acting costs three tensor ops.
  """

  def __init__(self, size: int, clip: float = 10.0, eps: float = 1e-8):
    super().__init__()
    self.clip, self.eps = clip, eps
    self.register_buffer("sum_mean", torch.zeros(size, dtype=torch.float64))
    self.register_buffer("sum_var", torch.ones(size, dtype=torch.float64))
    self.register_buffer("count", torch.zeros((), dtype=torch.float64))
    self.register_buffer("mean", torch.zeros(size))
    self.register_buffer("std", torch.ones(size))

  def forward(self, x: torch.Tensor) -> torch.Tensor:
    return torch.clamp((x - self.mean) / self.std, -self.clip, self.clip)

  @torch.no_grad()
  def update(self, batch: torch.Tensor) -> None:
    batch = batch.reshape(-1, batch.shape[-1]).to(torch.float64)
    n = batch.shape[0]
    batch_mean, batch_var = batch.mean(0), batch.var(0, unbiased=False)
    total = self.count + n
    delta = batch_mean - self.sum_mean
    self.sum_mean += delta * n / total
    m2 = self.sum_var * self.count + batch_var * n + delta.square() * self.count * n / total
    self.sum_var.copy_(m2 / total)
    self.count.copy_(total)
    self.mean.copy_(self.sum_mean)
    self.std.copy_(torch.sqrt(self.sum_var + self.eps))


class Agent(nn.Module):
  """pi(a|s) = N(mu(s), diag(exp(log_std))) and V(s), on normalized observations."""

  def __init__(self, obs_dim: int, act_dim: int, policy_hidden, value_hidden,
               activation: str = "tanh", init_log_std: float = 0.0):
    super().__init__()
    self.normalizer = RunningNormalizer(obs_dim)
    self.policy_mean = mlp([obs_dim, *policy_hidden, act_dim], activation, out_gain=0.01)
    self.log_std = nn.Parameter(torch.full((act_dim,), float(init_log_std)))
    self.value = mlp([obs_dim, *value_hidden, 1], activation, out_gain=1.0)

  def distribution(self, obs: torch.Tensor) -> torch.distributions.Normal:
    mean = self.policy_mean(self.normalizer(obs))
    return torch.distributions.Normal(mean, self.log_std.exp().expand_as(mean))

  def value_of(self, obs: torch.Tensor) -> torch.Tensor:
    return self.value(self.normalizer(obs)).squeeze(-1)

  # --- What actors need: the policy and its normalizer, as one flat float32 vector. ---

  def _policy_tensors(self) -> list[torch.Tensor]:
    return [*self.policy_mean.parameters(), self.log_std, self.normalizer.mean,
            self.normalizer.std]

  def policy_variables(self) -> np.ndarray:
    """Everything an actor needs to act, flattened; the runtime ships only this vector."""
    with torch.no_grad():
      return torch.cat([t.detach().reshape(-1).to(torch.float32)
                        for t in self._policy_tensors()]).numpy()

  def load_policy_variables(self, flat: np.ndarray) -> None:
    flat = torch.from_numpy(np.asarray(flat, np.float32))
    if flat.numel() != self.num_policy_variables():
      raise ValueError(f"policy variables have {flat.numel()} entries, expected "
                       f"{self.num_policy_variables()}")
    i = 0
    with torch.no_grad():
      for t in self._policy_tensors():
        t.copy_(flat[i:i + t.numel()].reshape(t.shape).to(t.dtype))
        i += t.numel()

  def num_policy_variables(self) -> int:
    return sum(t.numel() for t in self._policy_tensors())
