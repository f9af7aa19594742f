"""One optimizer step on a learned part's loss, eager: what a method's own networks (D, the
auxiliary critic) train with beside PPO.

The loss is a function `loss(module, *inputs) -> scalar`, written once next to its equation in
the method's module; the step around it is chosen by the build: `eager` here, or
rlff.agent.compiled_step.LossStep, the same step compiled into one graph (where
`runtime.compiled_update` compiles PPO's). Both take (module, optimizer, *inputs) and return
what the loss returns, a scalar or (scalar, its terms), detached, so a method never knows
which one it was given.

Each also gives `.evaluate(fn)`: `fn(module, *inputs)` without gradients, eager here and
compiled beside LossStep, for a pass a method makes over many rows outside its steps (SIL's
priorities over its whole replay, where eager torch.tanh alone is most of the cost).
"""

from collections.abc import Callable

import torch
from torch import nn

Loss = Callable[..., torch.Tensor]


def eager(loss: Loss, max_grad_norm: float | None = None):
  """The step on `loss`: backward, the global-norm clip where `max_grad_norm` is given, the
  optimizer's step."""

  def step(module: nn.Module, optimizer: torch.optim.Optimizer, *inputs):
    out = loss(module, *inputs)
    value, terms = out if isinstance(out, tuple) else (out, None)
    optimizer.zero_grad(set_to_none=True)
    value.backward()
    if max_grad_norm is not None:
      nn.utils.clip_grad_norm_(module.parameters(), max_grad_norm, foreach=True)
    optimizer.step()
    if terms is None:
      return value.detach()
    return value.detach(), tuple(term.detach() for term in terms)

  return step


def _evaluate(fn: Callable[..., torch.Tensor]) -> Callable[..., torch.Tensor]:
  """`fn` without gradients, eagerly: the same digits as calling it under torch.no_grad."""

  def evaluate(*inputs):
    with torch.no_grad():
      return fn(*inputs)

  return evaluate


eager.evaluate = _evaluate
