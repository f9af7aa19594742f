"""The PPO update of `ppo.update`, with its gradient written out and run in numpy.

Why it exists: on this project's networks (two MLPs of 64 units, 1024-sample minibatches) an
autograd step is half per-op overhead (BUILD_NOTES). The same arithmetic in numpy
launches a fraction of the ops: one flat buffer for every parameter (one gradient norm, one
Adam update), and the policy's and value's first layers, which read the same observation, as
one matrix product. It is the same update as `ppo.update` — the same loss, the same minibatch
order from the same generator, torch's gradient-norm clip and Adam — and the two agree to
float32 rounding (tests/agent/test_ppo_numpy.py: the gradient against autograd, whole updates
against `ppo.update`). The agent and the torch optimizer stay the state: each update reads
them into flat arrays and writes them back, so checkpoints, resume and switching between the
two updates are unchanged.

The gradient of the minibatch loss of `ppo.update`, for M samples:

  L = L_pi + c_v L_V - c_H H
  dL_pi/dlog pi_i = -A_i rho_i [A_i rho_i <= A_i clip(rho_i)] / M    (the term the min keeps)
  dlog pi_i/dmu_i = z_i / sigma,   dlog pi_i/dlog sigma = z_i^2 - 1,   z_i = (a_i - mu_i) / sigma
  dH/dlog sigma   = 1
  dL_V/dV_i       = (V_i - R_i) / M
  back through each layer y = f(x W + b):  g = dL/dy f'(y),  dW = x^T g,  db = 1^T g,
  dL/dx = g W^T  (f' from y: tanh 1 - y^2, relu [y > 0], elu [y > 0] + (y + 1) [y <= 0]).
"""

import numpy as np
import torch

from rlff.agent import ppo
from rlff.agent.networks import _LOG_2PI, NUMPY_ACTIVATIONS, FlatViews


def _tanh(x):
  """In place, with torch's kernel (vectorized: about twice numpy's on these arrays)."""
  torch.from_numpy(x).tanh_()
  return x


_ACTIVATIONS = {**NUMPY_ACTIVATIONS, "tanh": _tanh}  # The actors' ones, tanh the faster kernel.


def _through_tanh(grad, y):
  """grad * (1 - y^2), in place."""
  t = grad * y
  t *= y
  grad -= t


# dL/dx from dL/dy, in place, for y = f(x): each activation's derivative from its output.
_DERIVATIVES = {"tanh": _through_tanh,
                "relu": lambda grad, y: np.multiply(grad, y > 0, out=grad),
                "elu": lambda grad, y: np.multiply(grad, np.where(y > 0, 1.0, y + 1.0), out=grad,
                                                   casting="unsafe")}


class Layout:
  """Where each of the agent's tensors sits in one flat float32 array.

  Weights are held as (in, out), the transpose of torch's, so a layer is a contiguous x @ W;
  the first layers of the policy and the value are the two column blocks of one (obs, Hp + Hv)
  matrix, and their biases one vector, so both are computed by one product.
  """

  def __init__(self, agent):
    linears = lambda mlp: [m for m in mlp if isinstance(m, torch.nn.Linear)]
    self.policy, self.value = linears(agent.policy_mean), linears(agent.value)
    self.obs_dim = self.policy[0].in_features
    self.split = self.policy[0].out_features
    self.first = self.split + self.value[0].out_features
    rest = [*self.policy[1:], *self.value[1:]]
    sizes = [self.obs_dim * self.first, self.first, agent.log_std.numel(),
             *(m.weight.numel() + m.bias.numel() for m in rest)]
    self.size = int(np.sum(sizes))
    self.log_std = agent.log_std

  def views(self, flat: np.ndarray) -> dict:
    """{first: (W, b), policy: [(W, b)] after the first, value: [...], log_std, tensors:
    [(torch tensor, its view in (in, out) orientation)]}."""
    take = FlatViews(flat).take
    first = (take(self.obs_dim, self.first), take(self.first))
    log_std = take(self.log_std.numel())
    layer = lambda m: (take(m.in_features, m.out_features), take(m.out_features))
    policy, value = [layer(m) for m in self.policy[1:]], [layer(m) for m in self.value[1:]]
    (w, b), s = first, self.split
    tensors = [(self.policy[0].weight, w[:, :s]), (self.policy[0].bias, b[:s]),
               (self.value[0].weight, w[:, s:]), (self.value[0].bias, b[s:]),
               (self.log_std, log_std)]
    for modules, layers in ((self.policy[1:], policy), (self.value[1:], value)):
      for m, (w, b) in zip(modules, layers):
        tensors += [(m.weight, w), (m.bias, b)]
    return {"first": first, "policy": policy, "value": value, "log_std": log_std,
            "tensors": tensors}


def read_flat(layout: Layout, tensor_of) -> np.ndarray:
  """A flat array with `tensor_of(parameter)` (torch's layout) at each parameter's place."""
  flat = np.zeros(layout.size, np.float32)
  for param, view in layout.views(flat)["tensors"]:
    value = tensor_of(param).detach().numpy()
    view[...] = value.T if value.ndim == 2 else value
  return flat


def _write(layout: Layout, flat: np.ndarray) -> dict:
  """{parameter: tensor in torch's layout} from a flat array."""
  return {param: torch.from_numpy(np.ascontiguousarray(view.T if view.ndim == 2 else view))
          for param, view in layout.views(flat)["tensors"]}


def _forward(layers, x, activation):
  """The outputs of every layer (the input first), the last one linear."""
  outs = [x]
  for k, (weight, bias) in enumerate(layers):
    y = outs[-1] @ weight
    y += bias
    outs.append(activation(y) if k < len(layers) - 1 else y)
  return outs


def _backward(layers, outs, grad, grads, derivative, ones):
  """Fills `grads` ((dW, db) views) from dL/d(the last output); returns dL/d(the input)."""
  for k in range(len(layers) - 1, -1, -1):
    if k < len(layers) - 1:
      derivative(grad, outs[k + 1])
    np.matmul(outs[k].T, grad, out=grads[k][0])
    np.matmul(ones, grad, out=grads[k][1])  # The bias's sum over samples, as one product.
    grad = grad @ layers[k][0].T
  return grad


class Gradient:
  """dL/dtheta of one minibatch (or of its share of one) into one flat gradient buffer."""

  def __init__(self, layout: Layout, activation: str, rows: int, clip_eps: float,
               value_coef: float, entropy_coef: float, grad: np.ndarray | None = None):
    self.layout, self.clip_eps = layout, clip_eps
    self.value_coef, self.entropy_coef = value_coef, entropy_coef
    self.activation, self.derivative = _ACTIVATIONS[activation], _DERIVATIVES[activation]
    self.grad = np.zeros(layout.size, np.float32) if grad is None else grad
    self.g = layout.views(self.grad)
    self.first_grad = np.empty((rows, layout.first), np.float32)
    self.ones = np.ones(rows, np.float32)

  def __call__(self, p: dict, obs, action, old_log_prob, adv, ret, total: int | None = None):
    """Fills self.grad with dL/dtheta at the parameters `p` (views of the flat buffer) for
    normalized advantages `adv`; returns (L_pi, L_V). With `total`, these rows are a share
    of a minibatch of `total`: their terms of its loss, which add up over the shares."""
    total = total or len(ret)
    g, split, derivative = self.g, self.layout.split, self.derivative
    # Forward: the loss of ppo.update.
    hidden = obs @ p["first"][0]
    hidden += p["first"][1]
    hidden = self.activation(hidden)
    p_outs = _forward(p["policy"], hidden[:, :split], self.activation)
    v_outs = _forward(p["value"], hidden[:, split:], self.activation)
    inv_std = np.exp(-p["log_std"])
    z = (action - p_outs[-1]) * inv_std
    log_prob = (-0.5 * np.square(z).sum(1) - p["log_std"].sum()
                - 0.5 * action.shape[1] * _LOG_2PI)
    ratio = np.exp(log_prob - old_log_prob)
    clipped = np.clip(ratio, 1 - self.clip_eps, 1 + self.clip_eps)
    policy_loss = np.maximum(-adv * ratio, -adv * clipped).sum() / total
    v_error = v_outs[-1][:, 0] - ret
    value_loss = 0.5 * np.dot(v_error, v_error) / total
    # Backward: the equations of the module docstring.
    d_log_prob = np.where(adv * ratio <= adv * clipped, adv * ratio, 0.0) * (-1.0 / total)
    self.first_grad[:, :split] = _backward(p["policy"], p_outs, d_log_prob[:, None] * z * inv_std,
                                           g["policy"], derivative, self.ones)
    np.dot(d_log_prob, np.square(z) - 1.0, out=g["log_std"])
    g["log_std"] -= self.entropy_coef * len(ret) / total
    self.first_grad[:, split:] = _backward(p["value"], v_outs,
                                           (self.value_coef / total) * v_error[:, None],
                                           g["value"], derivative, self.ones)
    derivative(self.first_grad, hidden)
    np.matmul(obs.T, self.first_grad, out=g["first"][0])
    np.matmul(self.ones, self.first_grad, out=g["first"][1])
    return policy_loss, value_loss


class _Adam:
  """torch's gradient-norm clip and Adam (the optimizer's settings and state) on the flat
  buffers: torch's own calls cost more per step than the arithmetic on 10^4 parameters."""

  def __init__(self, layout: Layout, optimizer: torch.optim.Optimizer, value: np.ndarray):
    self.layout, self.optimizer, self.value = layout, optimizer, value
    state, first = optimizer.state, layout.policy[0].weight
    started = bool(state.get(first))
    moment = lambda key: (read_flat(layout, lambda p: state[p][key]) if started
                          else np.zeros_like(value))
    self.exp_avg, self.exp_avg_sq = moment("exp_avg"), moment("exp_avg_sq")
    self.step_count = float(state[first]["step"]) if started else 0.0
    group = optimizer.param_groups[0]
    if group["weight_decay"] or group["amsgrad"] or group["maximize"]:
      raise ValueError("the numpy update implements Adam without weight decay, amsgrad or "
                       "maximize")
    self.lr, (self.beta1, self.beta2), self.eps = group["lr"], group["betas"], group["eps"]

  def step(self, grad: np.ndarray, max_grad_norm: float) -> None:
    # clip_grad_norm_: g <- g min(1, c / (||g|| + 1e-6)).
    grad *= min(max_grad_norm / (np.sqrt(np.dot(grad, grad)) + 1e-6), 1.0)
    # Adam: m <- b1 m + (1 - b1) g,  v <- b2 v + (1 - b2) g^2,
    #       theta <- theta - lr / (1 - b1^t) m / (sqrt(v) / sqrt(1 - b2^t) + eps).
    self.step_count += 1
    b1, b2 = self.beta1, self.beta2
    self.exp_avg *= b1
    self.exp_avg += (1 - b1) * grad
    self.exp_avg_sq *= b2
    self.exp_avg_sq += (1 - b2) * np.square(grad)
    denom = np.sqrt(self.exp_avg_sq)
    denom *= 1.0 / np.sqrt(1 - b2 ** self.step_count)
    denom += self.eps
    self.value -= (self.lr / (1 - b1 ** self.step_count)) * self.exp_avg / denom

  def write_back(self) -> None:
    """The parameters into the agent, the moments into the optimizer, in torch's layout."""
    with torch.no_grad():
      for param, tensor in _write(self.layout, self.value).items():
        param.copy_(tensor)
    averages, squares = _write(self.layout, self.exp_avg), _write(self.layout, self.exp_avg_sq)
    for param in averages:
      self.optimizer.state[param] = {"step": torch.tensor(self.step_count),
                                     "exp_avg": averages[param], "exp_avg_sq": squares[param]}


def columns(minibatch: np.ndarray, obs_dim: int, act_dim: int) -> tuple:
  """(observation, action, old log-prob, advantage, return) of packed rows."""
  return (minibatch[:, :obs_dim], minibatch[:, obs_dim:obs_dim + act_dim], minibatch[:, -3],
          minibatch[:, -2], minibatch[:, -1])


class OnePiece:
  """Each minibatch's gradient in one piece, in this process."""

  def prepare(self, agent, layout: Layout, width: int, size: int, settings: tuple,
              obs_dim: int, act_dim: int):
    """(the flat parameters, the buffer each minibatch is gathered into, a step: params ->
    ((L_pi, L_V), gradient) of the minibatch in the buffer)."""
    del agent  # What a split over processes needs.
    value = read_flat(layout, lambda p: p)
    minibatch = np.empty((size, width), np.float32)
    gradient = Gradient(layout, settings[0], size, *settings[1:])
    step = lambda params: (gradient(params, *columns(minibatch, obs_dim, act_dim)),
                           gradient.grad)
    return value, minibatch, step

  def close(self) -> None:
    pass


class Update:
  """`ppo.update` (the same arguments and metrics) with the numpy gradient, for a policy with
  a state-independent std. `split` computes each minibatch's gradient: OnePiece here, or
  gradient_helper.TwoProcesses (its halves on two processes); `close` ends what it started."""

  def __init__(self, split=None):
    self.split = split or OnePiece()

  def __call__(self, agent, optimizer: torch.optim.Optimizer, batch: dict, *, epochs: int,
               num_minibatches: int, clip_eps: float, value_coef: float, entropy_coef: float,
               max_grad_norm: float, generator: torch.Generator) -> dict:
    if agent.state_dependent_std:
      raise ValueError("the numpy update needs network.state_dependent_std=False")
    activation = agent.activation
    layout = Layout(agent)
    with torch.no_grad():
      observation = agent.normalizer(batch["observation"])
    obs_dim, act_dim = observation.shape[1], batch["action"].shape[1]
    packed = np.concatenate([observation.numpy(), batch["action"].numpy(),
                             batch["log_prob"].numpy()[:, None],
                             batch["advantage"].numpy()[:, None],
                             batch["return"].numpy()[:, None]], axis=1)
    n = packed.shape[0]
    size = n // num_minibatches
    value, minibatch, step = self.split.prepare(
        agent, layout, packed.shape[1], size, (activation, clip_eps, value_coef, entropy_coef),
        obs_dim, act_dim)
    params, adam = layout.views(value), _Adam(layout, optimizer, value)
    policy_losses, value_losses = [], []
    for _ in range(epochs):
      order = torch.randperm(n, generator=generator).numpy()
      for k in range(num_minibatches):
        np.take(packed, order[k * size:(k + 1) * size], axis=0, out=minibatch)
        adv = minibatch[:, -2]
        adv -= adv.mean()
        adv /= np.sqrt(np.dot(adv, adv) / (size - 1)) + 1e-8  # torch's std: unbiased.
        (policy_loss, value_loss), grad = step(params)
        policy_losses.append(policy_loss)
        value_losses.append(value_loss)
        adam.step(grad, max_grad_norm)
    adam.write_back()
    return ppo.update_metrics(agent, batch, observation, float(np.mean(policy_losses)),
                              float(np.mean(value_losses)), clip_eps)

  def close(self) -> None:
    self.split.close()


def update(agent, optimizer: torch.optim.Optimizer, batch: dict, **settings) -> dict:
  """`ppo.update` with the numpy gradient, on one core."""
  return Update()(agent, optimizer, batch, **settings)
