"""The agent's networks: observation normalizer, Gaussian policy, value function.

The normalizer lives inside the agent module (its statistics are buffers), so it is saved and
restored with the weights: a policy without its normalizer is a different policy.
"""

import math

import numpy as np
import torch
from torch import nn

_LOG_2PI = math.log(2 * math.pi)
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

  def __init__(self, size: int, clip: float = 10.0, eps: float = 1e-8, enabled: bool = True):
    super().__init__()
    # Disabled (a control of the PPO tuning): the identity, statistics never updated, no clip.
    self.enabled = enabled
    self.clip, self.eps = (clip if enabled else math.inf), eps
    self.register_buffer("sum_mean", torch.zeros(size, dtype=torch.float64))
    self.register_buffer("sum_var", torch.ones(size, dtype=torch.float64))
    self.register_buffer("count", torch.zeros((), dtype=torch.float64))
    self.register_buffer("mean", torch.zeros(size))
    self.register_buffer("std", torch.ones(size))

  def forward(self, x: torch.Tensor) -> torch.Tensor:
    return torch.clamp((x - self.mean) / self.std, -self.clip, self.clip)

  @torch.no_grad()
  def update(self, batch: torch.Tensor) -> None:
    if not self.enabled:
      return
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
    # numpy's sqrt is IEEE's on every processor; torch's goes through MKL's vector math, whose
    # last bits differ between Intel and AMD (tests/training/golden_run.py).
    self.std.copy_(torch.from_numpy(np.sqrt(self.sum_var.numpy() + self.eps)))


class Agent(nn.Module):
  """pi(a|s) = N(mu(s), diag(sigma(s)^2)) and V(s), on normalized observations.

  sigma is exp(log_std), a parameter, by default. With `state_dependent_std` the policy MLP
  has a second head of A outputs and log sigma(s) = clamp(log_std + head(s), LOG_STD_MIN,
  LOG_STD_MAX): the parameter still sets the start (the head starts near 0, as the mean's
  does) and the bounds keep a state from driving its std to zero or infinity.
  """

  LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0

  def __init__(self, obs_dim: int, act_dim: int, policy_hidden, value_hidden,
               activation: str = "tanh", init_log_std: float = 0.0,
               state_dependent_std: bool = False, normalize_observations: bool = True):
    super().__init__()
    self.act_dim, self.state_dependent_std = act_dim, state_dependent_std
    self.activation = activation  # Both MLPs' (ACTIVATIONS); numpy ports of them read it.
    self.normalizer = RunningNormalizer(obs_dim, enabled=normalize_observations)
    heads = 2 if state_dependent_std else 1
    self.policy_mean = mlp([obs_dim, *policy_hidden, heads * act_dim], activation, out_gain=0.01)
    self.log_std = nn.Parameter(torch.full((act_dim,), float(init_log_std)))
    self.value = mlp([obs_dim, *value_hidden, 1], activation, out_gain=1.0)

  def _mean_log_std(self, norm_obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    out = self.policy_mean(norm_obs)
    if not self.state_dependent_std:
      return out, self.log_std
    mean, head = out[..., :self.act_dim], out[..., self.act_dim:]
    return mean, torch.clamp(self.log_std + head, self.LOG_STD_MIN, self.LOG_STD_MAX)

  def distribution(self, obs: torch.Tensor) -> torch.distributions.Normal:
    mean, log_std = self._mean_log_std(self.normalizer(obs))
    return torch.distributions.Normal(mean, log_std.exp().expand_as(mean))

  def value_of(self, obs: torch.Tensor) -> torch.Tensor:
    return self.value(self.normalizer(obs)).squeeze(-1)

  # The update's hot path works on observations normalized once per batch and writes the
  # Gaussian's log-density and entropy out (they are cheap in closed form; torch.distributions
  # adds validation and broadcasting on every call).

  def log_prob_normalized(self, norm_obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """log N(a; mu(s), diag(sigma^2)), summed over action dimensions."""
    mean, log_std = self._mean_log_std(norm_obs)
    z = (action - mean) * torch.exp(-log_std)
    return -0.5 * z.square().sum(-1) - log_std.sum(-1) - 0.5 * z.shape[-1] * _LOG_2PI

  def entropy(self, norm_obs: torch.Tensor | None = None) -> torch.Tensor:
    """H = sum(log sigma) + A/2 (1 + log 2 pi); with a state-dependent std, its mean over
    `norm_obs` (which it then needs)."""
    if self.state_dependent_std:
      if norm_obs is None:
        raise ValueError("a state-dependent std's entropy needs the observations")
      log_std_sum = self._mean_log_std(norm_obs)[1].sum(-1).mean()
    else:
      log_std_sum = self.log_std.sum()
    return log_std_sum + 0.5 * self.act_dim * (1.0 + _LOG_2PI)

  def value_normalized(self, norm_obs: torch.Tensor) -> torch.Tensor:
    return self.value(norm_obs).squeeze(-1)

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

  def numpy_policy(self) -> "NumpyPolicy":
    linears = [m for m in self.policy_mean if isinstance(m, nn.Linear)]
    return NumpyPolicy([tuple(m.weight.shape) for m in linears], self.activation,
                       self.normalizer.clip, self.state_dependent_std)


NUMPY_ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0),
                     "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0.0)))}


class FlatViews:
  """Consecutive views of one flat array, taken in order: how flat parameter vectors unpack."""

  def __init__(self, flat: np.ndarray):
    self.flat, self.offset = flat, 0

  def take(self, *shape) -> np.ndarray:
    n = int(np.prod(shape))
    out = self.flat[self.offset:self.offset + n].reshape(shape)
    self.offset += n
    return out


class NumpyPolicy:
  """The policy mean and std of `Agent`, evaluated with numpy from `policy_variables()`.

  Actors evaluate the policy on a handful of observations per step, where torch's per-call
  dispatch costs more than the arithmetic; numpy does the same math several times cheaper.
  tests/agent/test_networks.py checks that both agree.
  """

  def __init__(self, weight_shapes: list[tuple[int, int]], activation: str, clip: float,
               state_dependent_std: bool = False):
    self.weight_shapes, self.clip = weight_shapes, clip
    self.activation = NUMPY_ACTIVATIONS[activation]
    self.state_dependent_std = state_dependent_std
    self.act_dim = weight_shapes[-1][0] // (2 if state_dependent_std else 1)

  def load(self, flat: np.ndarray) -> None:
    """Unpacks the layout of Agent._policy_tensors: (W, b) per layer, log_std, mean, std."""
    flat = np.asarray(flat, np.float32)
    views = FlatViews(flat)
    take = views.take
    self.layers = [(take(n_out, n_in).T.copy(), take(n_out)) for n_out, n_in in self.weight_shapes]
    obs_dim = self.weight_shapes[0][1]
    self.log_std = take(self.act_dim)
    self.obs_mean, self.obs_std = take(obs_dim), take(obs_dim)
    if views.offset != flat.size:
      raise ValueError(f"policy variables have {flat.size} entries, expected {views.offset}")

  def _forward(self, obs: np.ndarray) -> np.ndarray:
    x = (obs - self.obs_mean) / self.obs_std
    # np.clip, without its wrapper's cost (a few microseconds, a step of every actor).
    np.minimum(np.maximum(x, -self.clip, out=x), self.clip, out=x)
    for k, (weight, bias) in enumerate(self.layers):
      x = x @ weight + bias
      if k < len(self.layers) - 1:
        x = self.activation(x)
    return x

  def mean(self, obs: np.ndarray) -> np.ndarray:
    x = self._forward(obs)
    return x[..., :self.act_dim] if self.state_dependent_std else x

  def mean_log_std(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """mu(s) and log sigma(s) (broadcast to the mean's shape), as Agent computes them."""
    x = self._forward(obs)
    if not self.state_dependent_std:
      return x, np.broadcast_to(self.log_std, x.shape)
    log_std = np.clip(self.log_std + x[..., self.act_dim:], Agent.LOG_STD_MIN, Agent.LOG_STD_MAX)
    return x[..., :self.act_dim], log_std
