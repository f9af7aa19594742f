"""The gradient of `ppo.update`'s minibatch loss, written out, on one flat parameter buffer.

Why it exists: on this project's networks (two MLPs of 64 units, 1024-sample minibatches) an
autograd step is half per-op overhead (BUILD_NOTES). Written out, the same arithmetic is a
short list of calls on preallocated arrays: one flat buffer holds every parameter (so the
optimizer is one gradient norm and one Adam update), the policy's and value's first layers,
which read the same observation, are one matrix product, and every activation is held as
(units, samples), so each sample's values (advantages, ratios, the value head) are contiguous
rows and every product is a plain W @ x. The arrays are numpy's; matrix products and the
activations' kernels run through torch on the same memory (MKL, about a quarter faster than
numpy's OpenBLAS at these sizes), per-sample arithmetic through numpy. The result agrees with
autograd to float32 rounding (tests/agent/test_ppo_gradient.py).

The gradient of the minibatch loss of `ppo.update`, for M samples:

  L = L_pi + c_v L_V - c_H H
  dL_pi/dlog pi_i = -A_i rho_i [A_i rho_i <= A_i clip(rho_i)] / M    (the term the min keeps)
  dlog pi_i/dmu_i = z_i / sigma,   dlog pi_i/dlog sigma = z_i^2 - 1,   z_i = (a_i - mu_i) / sigma
  dH/dlog sigma   = 1
  dL_V/dV_i       = (V_i - R_i) / M
  back through each layer y = f(W x + b) (x, y as units x samples):  g = dL/dy f'(y),
  dW = g x^T,  db = g 1,  dL/dx = W^T g   (f' from y, as autograd computes it).
"""

import numpy as np
import torch

from rlff.agent.networks import _LOG_2PI, FlatViews

_T = torch.from_numpy
_aten = torch.ops.aten

# y <- f(y), in place.
_ACTIVATIONS = {"tanh": torch.Tensor.tanh_, "relu": torch.Tensor.relu_,
                "elu": torch.nn.functional.elu_}
# g <- g f'(y), in place, from the output y: autograd's own backward kernels.
_DERIVATIVES = {
    "tanh": lambda g, y: _aten.tanh_backward.grad_input(g, y, grad_input=g),
    "relu": lambda g, y: _aten.threshold_backward.grad_input(g, y, 0.0, grad_input=g),
    "elu": lambda g, y: _aten.elu_backward.grad_input(g, 1.0, 1.0, 1.0, True, y, grad_input=g)}


class Layout:
  """Where each of the agent's tensors sits in one flat float32 array, in torch's orientation
  ((out, in) weights). The first layers of the policy and the value are the two row blocks of
  one (Hp + Hv, obs) matrix, their biases one vector, so both are computed by one product."""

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
    [(torch parameter, its view)]} of a flat array (or of a tensor on one)."""
    take = FlatViews(flat).take
    first = (take(self.first, self.obs_dim), take(self.first))
    log_std = take(self.log_std.numel())
    layer = lambda m: (take(m.out_features, m.in_features), take(m.out_features))
    policy, value = [layer(m) for m in self.policy[1:]], [layer(m) for m in self.value[1:]]
    (w, b), s = first, self.split
    tensors = [(self.policy[0].weight, w[:s]), (self.policy[0].bias, b[:s]),
               (self.value[0].weight, w[s:]), (self.value[0].bias, b[s:]),
               (self.log_std, log_std)]
    for modules, layers in ((self.policy[1:], policy), (self.value[1:], value)):
      for m, (w, b) in zip(modules, layers):
        tensors += [(m.weight, w), (m.bias, b)]
    return {"first": first, "policy": policy, "value": value, "log_std": log_std,
            "tensors": tensors}


def read_flat(layout: Layout, tensor_of) -> np.ndarray:
  """A flat array with `tensor_of(parameter)` at each parameter's place."""
  flat = np.zeros(layout.size, np.float32)
  for param, view in layout.views(flat)["tensors"]:
    view[...] = tensor_of(param).detach().numpy()
  return flat


def write_flat(layout: Layout, flat: np.ndarray) -> dict:
  """{parameter: a tensor of its values} from a flat array."""
  return {param: torch.from_numpy(view.copy()) for param, view in layout.views(flat)["tensors"]}


def _forward(layers, x, outs, activation) -> None:
  """outs[k] <- f(W_k outs[k-1] + b_k) from x, the last layer linear."""
  for k, (weight, bias) in enumerate(layers):
    torch.mm(weight, x, out=outs[k])
    outs[k] += bias[:, None]
    if k < len(layers) - 1:
      activation(outs[k])
    x = outs[k]


def _backward(layers, x, outs, grad, grads, outs_grad, inputs_grad, derivative) -> None:
  """Fills `grads` ((dW, db) views) from `grad` = dL/d(the last output), through dL/douts[k]
  in outs_grad[k]; writes dL/dx into `inputs_grad`."""
  for k in range(len(layers) - 1, -1, -1):
    if k < len(layers) - 1:
      derivative(grad, outs[k])
    below, below_grad = (outs[k - 1], outs_grad[k - 1]) if k else (x, inputs_grad)
    torch.mm(grad, below.T, out=grads[k][0])
    torch.sum(grad, 1, out=grads[k][1])
    torch.mm(layers[k][0].T, grad, out=below_grad)
    grad = below_grad


class Gradient:
  """dL/dtheta of the samples in `minibatch` (their share of a minibatch of `total`, whose
  loss terms add up over the shares) at the parameters in the flat array `value`, into the
  flat array `grad`. `minibatch` is feature-major: rows observation, action, old log-prob,
  normalized advantage, return; one column a sample."""

  def __init__(self, layout: Layout, value: np.ndarray, minibatch: np.ndarray, activation: str,
               clip_eps: float, value_coef: float, entropy_coef: float,
               total: int | None = None, grad: np.ndarray | None = None):
    self.clip_eps, self.value_coef, self.entropy_coef = clip_eps, value_coef, entropy_coef
    self.activation, self.derivative = _ACTIVATIONS[activation], _DERIVATIVES[activation]
    self.grad = np.zeros(layout.size, np.float32) if grad is None else grad
    self.split, rows = layout.split, minibatch.shape[1]
    self.total = total or rows
    self.log_std = layout.views(value)["log_std"]
    self.g_log_std = layout.views(self.grad)["log_std"]
    self.p, self.g = layout.views(_T(value)), layout.views(_T(self.grad))
    obs_dim, act_dim = layout.obs_dim, self.log_std.size
    self.obs, self.action = _T(minibatch)[:obs_dim], minibatch[obs_dim:obs_dim + act_dim]
    self.old_log_prob, self.adv, self.ret = minibatch[-3], minibatch[-2], minibatch[-1]
    self.hidden, self.hidden_grad = torch.empty(layout.first, rows), torch.empty(layout.first, rows)
    buffers = lambda layers: [torch.empty(w.shape[0], rows) for w, _ in layers]
    self.p_outs, self.v_outs = buffers(self.p["policy"]), buffers(self.p["value"])
    self.p_grads, self.v_grads = buffers(self.p["policy"][:-1]), buffers(self.p["value"][:-1])

  def __call__(self) -> tuple[float, float]:
    """Fills self.grad with dL/dtheta; returns this share's (L_pi, L_V) terms."""
    p, g, split, total = self.p, self.g, self.split, self.total
    # Forward: the loss of ppo.update.
    torch.mm(p["first"][0], self.obs, out=self.hidden)
    self.hidden += p["first"][1][:, None]
    self.activation(self.hidden)
    _forward(p["policy"], self.hidden[:split], self.p_outs, self.activation)
    _forward(p["value"], self.hidden[split:], self.v_outs, self.activation)
    inv_std = np.exp(-self.log_std)[:, None]
    z = (self.action - self.p_outs[-1].numpy()) * inv_std
    z_squared = np.square(z)
    log_prob = (-0.5 * z_squared.sum(0) - self.log_std.sum()
                - 0.5 * len(self.log_std) * _LOG_2PI)
    adv = self.adv
    ratio = np.exp(log_prob - self.old_log_prob)
    surrogate, clipped = adv * ratio, adv * np.clip(ratio, 1 - self.clip_eps, 1 + self.clip_eps)
    policy_loss = -np.minimum(surrogate, clipped).sum() / total
    v_error = self.v_outs[-1].numpy()[0] - self.ret
    value_loss = 0.5 * np.dot(v_error, v_error) / total
    # Backward: the equations of the module docstring.
    d_log_prob = np.where(surrogate <= clipped, surrogate, 0.0) * (-1.0 / total)
    np.matmul(z_squared - 1.0, d_log_prob, out=self.g_log_std)
    self.g_log_std -= self.entropy_coef * len(v_error) / total
    d_mean = self.p_outs[-1].numpy()  # The mean's buffer holds dL/dmu from here on.
    np.multiply(z, inv_std, out=d_mean)
    d_mean *= d_log_prob
    _backward(p["policy"], self.hidden[:split], self.p_outs, self.p_outs[-1], g["policy"],
              self.p_grads, self.hidden_grad[:split], self.derivative)
    np.multiply(v_error, self.value_coef / total, out=self.v_outs[-1].numpy()[0])
    _backward(p["value"], self.hidden[split:], self.v_outs, self.v_outs[-1], g["value"],
              self.v_grads, self.hidden_grad[split:], self.derivative)
    self.derivative(self.hidden_grad, self.hidden)
    torch.mm(self.hidden_grad, self.obs.T, out=g["first"][0])
    torch.sum(self.hidden_grad, 1, out=g["first"][1])
    return float(policy_loss), float(value_loss)
