"""An optional accelerator: PPO's minibatch step (`ppo.autograd_step`) compiled into one graph,
and the same for a method's own networks (`LossStep`, rlff.agent.adam_step's eager step).

Why it exists: the step on rlff's networks (two 64-64 MLPs, 1,024 rows) is mostly a fixed cost
per tensor op, not arithmetic (`launch/bench.py --update_options` times it): eager autograd
sends some hundred small ops through the dispatcher and the autograd engine. `torch.compile` of
the loss alone leaves the backward, the clip and Adam eager and gains little; here the whole
step is one function of tensors, so it compiles into one graph and the ops fuse into a few C++
loops.

It is the same step, written with torch's public functional forms so it can be traced:
- the gradient of `ppo.minibatch_loss` itself (not a copy of it), or of a method's loss
  function, by `torch.func.grad`, through `torch.func.functional_call`, so a changed loss is
  compiled as changed (a loss may itself take `torch.func.grad`, as D's gradient penalty does);
- `clip_grad_norm_`'s rule: g * min(1, max_norm / (||g||_2 + 1e-6)) over all parameters at once;
- Adam by `torch.optim.adam.adam`, the function `torch.optim.Adam.step` calls, on the
  optimizer's own state, so a checkpoint is the same either way and either step can go on
  from the other's.

What differs is the last bits: compiled kernels order float sums their own way and are built
for this processor, so runs with it do not match eager ones, nor one processor another,
digit for digit (the golden runs use the eager step). It needs a C++ compiler at run time
and compiles once per process (seconds with torch's on-disk cache, a minute without).
Deleting this module and its lines in rlff/training/build.py leaves rlff whole.
"""

import atexit
import getpass
import os
import re
import shutil
import tempfile

import torch
from torch import nn
from torch.optim import adam

from rlff.agent import adam_step, ppo


def cache_dir_problem() -> str | None:
  """Why the compiler's cache directory cannot be made here, or None where it can.

  torch makes it (TORCHINDUCTOR_CACHE_DIR, else torchinductor_<user> in the temporary
  directory, as torch._inductor.runtime.cache_dir_utils decides) the first time torch._dynamo
  is imported, which the eager update's fused Adam does too; importing torch's own rule would
  import torch._dynamo, so the rule is read here without it.
  """
  path = os.environ.get("TORCHINDUCTOR_CACHE_DIR")
  if path is None:
    try:
      user = getpass.getuser()
    except (KeyError, OSError):
      user = f"uid_{os.getuid()}"
    path = os.path.join(tempfile.gettempdir(),
                        "torchinductor_" + re.sub(r'[\\/:*?"<>|]', "_", user))
  try:
    os.makedirs(path, exist_ok=True)
  except OSError as e:
    return f"the compiler's cache directory {path} cannot be made ({e.strerror})"
  return None


def use_private_cache_dir() -> str:
  """Points torch at a new private cache directory, so that importing torch._dynamo (the eager
  update's Adam does) works where the configured one cannot be made; returns it. Nothing in it
  outlives the process, so it is removed when the process exits."""
  os.environ["TORCHINDUCTOR_CACHE_DIR"] = path = tempfile.mkdtemp(prefix="rlff-torch-cache-")
  atexit.register(shutil.rmtree, path, ignore_errors=True)
  return path


class _Objective(nn.Module):
  """`loss(module, *inputs)` as a module's forward, so functional_call can swap the module's
  weights; a loss returns a scalar or (scalar, its terms)."""

  def __init__(self, module: nn.Module, loss):
    super().__init__()
    self.module, self.loss = module, loss

  def forward(self, *inputs, **hyper):
    value = self.loss(self.module, *inputs, **hyper)
    return value if isinstance(value, tuple) else (value, ())


def _ppo_loss(agent, *minibatch, **hyper):
  loss, policy_loss, value_loss = ppo.minibatch_loss(agent, *minibatch, **hyper)
  return loss, (policy_loss, value_loss)


class _Compiled:
  """The compiled step of one loss, compiled once per module it is called with.

  Weights and Adam's state are the graph's inputs, read from the module and the optimizer on
  every call: a restored checkpoint replaces the optimizer's state tensors, and the next step
  must use the new ones.
  """

  def __init__(self, loss, clip: bool):
    self._loss, self._clip = loss, clip
    self._compiled, self._module_id = None, None
    self._lr = torch.zeros(())  # An input, not a constant: annealing it must not recompile.

  def run(self, module: nn.Module, optimizer: torch.optim.Optimizer, inputs: tuple, hyper: dict,
          max_grad_norm: float, parameters=None, states=None):
    if self._module_id != id(module):
      self._compiled, self._module_id = _compile(module, self._loss, self._clip), id(module)
    group = _plain_adam_group(optimizer)
    if parameters is None:
      parameters = [p.detach() for p in module.parameters()]
      states = [_adam_state(optimizer, p) for p in module.parameters()]
      states = ([s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states],
                [s["step"] for s in states])
    self._lr.fill_(group["lr"])
    return self._compiled(
        parameters, *states, inputs, hyper,
        {"lr": self._lr, "beta1": group["betas"][0], "beta2": group["betas"][1],
         "eps": group["eps"], "max_grad_norm": max_grad_norm})

  def run_on_copies(self, module, optimizer, inputs, hyper, max_grad_norm) -> None:
    """The step on copies of the module's weights and fresh Adam state: whatever keeps the
    compiler from working here fails now, and nothing of the module or the optimizer changes."""
    parameters = [p.detach().clone() for p in module.parameters()]
    states = ([torch.zeros_like(p) for p in parameters], [torch.zeros_like(p) for p in parameters],
              [torch.zeros((), dtype=torch.float32) for _ in parameters])
    self.run(module, optimizer, inputs, hyper, max_grad_norm, parameters, states)


class CompiledStep:
  """`ppo.autograd_step`, compiled once per agent it is called with."""

  def __init__(self):
    self._step = _Compiled(_ppo_loss, clip=True)

  def __call__(self, agent, optimizer: torch.optim.Optimizer, obs, action, old_log_prob, adv,
               ret, *, clip_eps: float, value_coef: float, entropy_coef: float,
               max_grad_norm: float) -> tuple[torch.Tensor, torch.Tensor]:
    _, (policy_loss, value_loss) = self._step.run(
        agent, optimizer, (obs, action, old_log_prob, adv, ret),
        {"clip_eps": clip_eps, "value_coef": value_coef, "entropy_coef": entropy_coef},
        max_grad_norm)
    return policy_loss, value_loss

  def compile_now(self, agent, optimizer: torch.optim.Optimizer, rows: int, obs_dim: int,
                  act_dim: int, *, clip_eps: float, value_coef: float, entropy_coef: float,
                  max_grad_norm: float) -> None:
    """Compiles the step for `agent` by running it once on copies of its weights, fresh Adam
    state and zero minibatches shaped as the update's: whatever keeps the compiler from working
    here (no cache directory, no compiler, an inductor error) fails now, before a run writes
    anything, and nothing of the agent or the optimizer changes."""
    packed = torch.zeros(rows, obs_dim + act_dim + 3)  # Sliced as ppo.update slices its own.
    minibatch = (packed[:, :obs_dim], packed[:, obs_dim:obs_dim + act_dim], packed[:, -3],
                 packed[:, -2], packed[:, -1])
    self._step.run_on_copies(
        agent, optimizer, minibatch,
        {"clip_eps": clip_eps, "value_coef": value_coef, "entropy_coef": entropy_coef},
        max_grad_norm)


class LossStep:
  """rlff.agent.adam_step.eager(loss, max_grad_norm), compiled: the step a method's own
  network takes, where the build compiles PPO's. Each new shape of the inputs compiles anew
  (in seconds, from torch's cache), so a method calls it on minibatches of one size."""

  def __init__(self, loss, max_grad_norm: float | None = None):
    self._step = _Compiled(loss, clip=max_grad_norm is not None)
    self._max_grad_norm = 0.0 if max_grad_norm is None else max_grad_norm

  def __call__(self, module: nn.Module, optimizer: torch.optim.Optimizer, *inputs):
    value, terms = self._step.run(module, optimizer, inputs, {}, self._max_grad_norm)
    return (value, terms) if terms else value

  @staticmethod
  def evaluate(fn):
    """adam_step.eager.evaluate(fn), compiled: `fn` without gradients in one fused graph, for
    inputs whose number of rows changes from call to call (a replay that fills) without
    compiling anew."""
    return adam_step.eager.evaluate(torch.compile(fn, dynamic=True))


def _plain_adam_group(optimizer: torch.optim.Optimizer) -> dict:
  if not isinstance(optimizer, torch.optim.Adam) or len(optimizer.param_groups) != 1:
    raise ValueError("the compiled step implements Adam with one parameter group")
  group = optimizer.param_groups[0]
  if group["amsgrad"] or group["weight_decay"] or group["maximize"]:
    raise ValueError("the compiled step implements plain Adam (no amsgrad, weight decay or "
                     "maximize)")
  return group


def _adam_state(optimizer: torch.optim.Optimizer, p: torch.Tensor) -> dict:
  """The parameter's Adam state, made as torch.optim.Adam(fused=True) makes it on its first
  step if there is none yet."""
  state = optimizer.state[p]
  if not state:
    state.update(step=torch.zeros((), dtype=torch.float32),
                 exp_avg=torch.zeros_like(p, memory_format=torch.preserve_format),
                 exp_avg_sq=torch.zeros_like(p, memory_format=torch.preserve_format))
  return state


def _compile(module: nn.Module, loss, clip: bool):
  objective = _Objective(module, loss)
  names = [f"module.{name}" for name, _ in module.named_parameters()]

  def value(weights, inputs, hyper):
    total, terms = torch.func.functional_call(objective, dict(zip(names, weights)), inputs, hyper)
    return total, (total.detach(), tuple(term.detach() for term in terms))

  def step(weights, exp_avgs, exp_avg_sqs, steps, inputs, hyper, opt):
    grads, (total, terms) = torch.func.grad(value, has_aux=True)(weights, inputs, hyper)
    if clip:  # clip_grad_norm_'s rule, over all parameters at once.
      norm = torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g) for g in grads]))
      scale = torch.clamp(opt["max_grad_norm"] / (norm + 1e-6), max=1.0)
      grads = [g * scale for g in grads]
    adam.adam(weights, list(grads), exp_avgs, exp_avg_sqs, [], steps, foreach=False,
              amsgrad=False, beta1=opt["beta1"], beta2=opt["beta2"], lr=opt["lr"],
              weight_decay=0.0, eps=opt["eps"], maximize=False)
    return total, terms

  return torch.compile(step, dynamic=False)
