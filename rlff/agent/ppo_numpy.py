"""The PPO update of `ppo.update`, with the gradient of rlff/agent/ppo_gradient.py.

It is the same update as `ppo.update` — the same loss, the same minibatch order from the same
generator, torch's gradient-norm clip and Adam — and the two agree to float32 rounding
(tests/agent/test_ppo_numpy.py). The agent and the torch optimizer stay the state: each update
reads them into flat arrays and writes them back, so checkpoints, resume and switching between
the two updates are unchanged.

A minibatch's gradient is always the sum of its two halves' (column ranges of it), first +
second: both computed here (OneProcess), or the second in a helper process that replicates the
optimizer (gradient_helper.TwoProcesses). The numbers do not depend on which process computed a
half: `runtime.learner_processes` changes the speed only.
"""

import contextlib

import numpy as np
import torch

from rlff.agent import ppo
from rlff.agent.ppo_gradient import Gradient, Layout, read_flat, write_flat


class FlatAdam:
  """torch's gradient-norm clip and Adam on flat buffers: Adam as one call of torch's fused
  kernel (the one `fused=True` runs per tensor) on the whole buffer; the optimizer's own step
  costs more than the arithmetic on 10^4 parameters."""

  def __init__(self, value: np.ndarray, exp_avg: np.ndarray, exp_avg_sq: np.ndarray,
               step_count: float, lr: float, betas: tuple, eps: float):
    self.value, self.exp_avg, self.exp_avg_sq = value, exp_avg, exp_avg_sq
    self.step_count = torch.tensor(float(step_count))
    self.lr, (self.beta1, self.beta2), self.eps = lr, betas, eps
    self._tensors = [[torch.from_numpy(x)] for x in (value, exp_avg, exp_avg_sq)]

  def step(self, grad: np.ndarray, max_grad_norm: float) -> None:
    # clip_grad_norm_: g <- g min(1, c / (||g|| + 1e-6)).
    grad *= min(max_grad_norm / (np.sqrt(np.dot(grad, grad)) + 1e-6), 1.0)
    # Adam: m <- b1 m + (1 - b1) g,  v <- b2 v + (1 - b2) g^2,
    #       theta <- theta - lr / (1 - b1^t) m / (sqrt(v) / sqrt(1 - b2^t) + eps).
    self.step_count += 1
    value, exp_avg, exp_avg_sq = self._tensors
    torch._fused_adam_(value, [torch.from_numpy(grad)], exp_avg, exp_avg_sq, [],  # pylint: disable=protected-access
                       [self.step_count], lr=self.lr, beta1=self.beta1, beta2=self.beta2,
                       weight_decay=0.0, eps=self.eps, amsgrad=False, maximize=False)


def read_adam(layout: Layout, optimizer: torch.optim.Optimizer) -> FlatAdam:
  """The agent's parameters and the optimizer's state and settings, flat."""
  group = optimizer.param_groups[0]
  if group["weight_decay"] or group["amsgrad"] or group["maximize"]:
    raise ValueError("the numpy update implements Adam without weight decay, amsgrad or "
                     "maximize")
  value = read_flat(layout, lambda p: p)
  state, first = optimizer.state, layout.policy[0].weight
  started = bool(state.get(first))
  moment = lambda key: (read_flat(layout, lambda p: state[p][key]) if started
                        else np.zeros_like(value))
  return FlatAdam(value, moment("exp_avg"), moment("exp_avg_sq"),
                  float(state[first]["step"]) if started else 0.0, group["lr"], group["betas"],
                  group["eps"])


def write_adam(layout: Layout, optimizer: torch.optim.Optimizer, adam: FlatAdam) -> None:
  """The parameters into the agent, the moments into the optimizer, in torch's layout."""
  with torch.no_grad():
    for param, tensor in write_flat(layout, adam.value).items():
      param.copy_(tensor)
  averages, squares = write_flat(layout, adam.exp_avg), write_flat(layout, adam.exp_avg_sq)
  for param in averages:
    optimizer.state[param] = {"step": adam.step_count.clone(), "exp_avg": averages[param],
                              "exp_avg_sq": squares[param]}


def pack(observation: np.ndarray, batch: dict) -> np.ndarray:
  """The batch as one array, a row a sample: columns observation, action, old log-prob,
  advantage, return (a Share gathers a minibatch's rows and transposes them into the
  feature-major layout ppo_gradient.Gradient reads)."""
  return np.concatenate([observation, batch["action"].numpy(), batch["log_prob"].numpy()[:, None],
                         batch["advantage"].numpy()[:, None], batch["return"].numpy()[:, None]],
                        axis=1)


def centered_advantages(packed: np.ndarray, index: np.ndarray) -> tuple[np.ndarray, float]:
  """(A - mean A, std A) over a minibatch, as ppo.update normalizes (torch's std: unbiased)."""
  adv = packed[index, -2]
  adv -= adv.mean()
  return adv, float(np.sqrt(np.dot(adv, adv) / (len(adv) - 1)) + 1e-8)


class Share:
  """Samples lo:hi of each minibatch of `packed` (the packed batch, a row a sample),
  gathered into this share's own buffer, and their gradient."""

  def __init__(self, layout: Layout, value: np.ndarray, packed: np.ndarray, lo: int,
               hi: int, size: int, settings: tuple, grad: np.ndarray | None = None):
    self.packed_rows, self.lo, self.hi = torch.from_numpy(packed), lo, hi
    width = packed.shape[1]
    self.gathered = torch.empty(hi - lo, width)
    self.minibatch = np.empty((width, hi - lo), np.float32)
    self.gradient = Gradient(layout, value, self.minibatch, *settings, total=size, grad=grad)

  def __call__(self, index: torch.Tensor, centered: np.ndarray, scale: float) -> tuple:
    """This share's (L_pi, L_V) terms of the minibatch `index`; its gradient in .gradient.grad.
    Gathered by rows (a sample's values are adjacent) and then transposed: a feature-major
    gather touches a cache line per value."""
    torch.index_select(self.packed_rows, 0, index[self.lo:self.hi], out=self.gathered)
    torch.from_numpy(self.minibatch).copy_(self.gathered.T)
    np.divide(centered[self.lo:self.hi], scale, out=self.minibatch[-2])
    return self.gradient()


def run_epochs(packed: np.ndarray, orders: np.ndarray, size: int, adam: FlatAdam,
               max_grad_norm: float, minibatch_gradient) -> list:
  """PPO's epochs over the packed batch: for each minibatch of each order, its normalized
  advantages, `minibatch_gradient(index, centered, scale) -> ((L_pi, L_V), dL/dtheta)`, an
  Adam step. Returns the losses. Run alike by the learner and by a helper process."""
  losses = []
  for order in orders:
    for k in range(len(order) // size):
      index = order[k * size:(k + 1) * size]
      minibatch_losses, grad = minibatch_gradient(torch.from_numpy(index),
                                                  *centered_advantages(packed, index))
      losses.append(minibatch_losses)
      adam.step(grad, max_grad_norm)
  return losses


def summed(first: tuple, second: tuple, out: np.ndarray) -> tuple:
  """A minibatch's ((L_pi, L_V), gradient) from its halves', first + second: always this sum
  in this order, wherever each half was computed."""
  (first_losses, first_grad), (second_losses, second_grad) = first, second
  return ((first_losses[0] + second_losses[0], first_losses[1] + second_losses[1]),
          np.add(first_grad, second_grad, out=out))


class OneProcess:
  """Both halves of each minibatch in this process."""

  def run(self, agent, layout: Layout, adam: FlatAdam, packed: np.ndarray, orders: np.ndarray,
          size: int, settings: tuple, max_grad_norm: float) -> list:
    del agent  # What a split over processes needs.
    halves = [Share(layout, adam.value, packed, lo, hi, size, settings)
              for lo, hi in ((0, size // 2), (size // 2, size))]
    total = np.empty_like(adam.value)
    step = lambda index, centered, scale: summed(
        *((half(index, centered, scale), half.gradient.grad) for half in halves), total)
    return run_epochs(packed, orders, size, adam, max_grad_norm, step)

  def close(self) -> None:
    pass


@contextlib.contextmanager
def denormals_flushed():
  """Float arithmetic in this thread with denormal numbers read and written as zero. Deep in
  the backward pass products underflow to denormals, on which the CPU's vector units take a
  slow path (a likely gain, within one run's noise in training: BUILD_NOTES 2026-12-15, `7c86573`); no
  value of the loss is that small.
  The flag is the thread's, so it is set around the update only (the default update and the
  learner's other arithmetic never see it)."""
  torch.set_flush_denormal(True)
  try:
    yield
  finally:
    torch.set_flush_denormal(False)


class Update:
  """`ppo.update` (the same arguments and metrics) with the written-out gradient, for a policy
  with a state-independent std. `split` runs the epochs: OneProcess here, or
  gradient_helper.TwoProcesses (each minibatch's second half in a helper process); `close`
  ends what it started."""

  def __init__(self, split=None):
    self.split = split or OneProcess()

  def __call__(self, agent, optimizer: torch.optim.Optimizer, batch: dict, *, epochs: int,
               num_minibatches: int, clip_eps: float, value_coef: float, entropy_coef: float,
               max_grad_norm: float, generator: torch.Generator) -> dict:
    if agent.state_dependent_std:
      raise ValueError("the numpy update needs network.state_dependent_std=False")
    layout = Layout(agent)
    with torch.no_grad():
      observation = agent.normalizer(batch["observation"])
    packed = pack(observation.numpy(), batch)
    n = packed.shape[0]
    orders = np.stack([torch.randperm(n, generator=generator).numpy() for _ in range(epochs)])
    adam = read_adam(layout, optimizer)
    with denormals_flushed():
      losses = self.split.run(agent, layout, adam, packed, orders, n // num_minibatches,
                              (agent.activation, clip_eps, value_coef, entropy_coef),
                              max_grad_norm)
    write_adam(layout, optimizer, adam)
    policy_loss, value_loss = np.mean(losses, axis=0)
    return ppo.update_metrics(agent, batch, observation, float(policy_loss), float(value_loss),
                              clip_eps)

  def close(self) -> None:
    self.split.close()


def update(agent, optimizer: torch.optim.Optimizer, batch: dict, **settings) -> dict:
  """`ppo.update` with the written-out gradient, on one core."""
  return Update()(agent, optimizer, batch, **settings)
