"""PPO's update alone, on a synthetic batch, one thread unless said (the update's cost does not
depend on the values):

  update_step    milliseconds per minibatch step for minibatches from 128 samples to the whole
                 batch; then `update_cost`, a line fitted through the sizes up to the config's
                 minibatch (fixed ms a step + ms per 1000 samples), the share of the config's
                 step that is arithmetic (the ratio an update with no per-op overhead at all
                 would reach) and `half_minibatch_ratio`, a step on half the samples over a full
                 one (what splitting each minibatch over two cores would reach if they cost
                 nothing to keep in step);
  update_option  the whole update (the config's epochs and minibatches) as training runs it
                 (`as_trained`: fused Adam), with Adam's `foreach` form, on two threads, with
                 `torch.compile` of the minibatch loss, compiled on two threads, and the whole
                 minibatch step compiled (`compiled_step`, runtime.compiled_update); then one
                 and two threads at half and twice the minibatch, and `speedup`, the seconds of
                 `against` (as_trained, or one thread at the same rows) over the option's;
  update_against the whole update with the default settings and with --train_against's,
                 alternating, and `update_ratio`, the first's seconds over the second's.

Every figure times `rlff.agent.ppo.update` with the agent, optimizer and minibatch step that
`rlff.training.build.make_learner` builds, so it is the update training runs.
"""

import contextlib
import time
import typing
from unittest import mock

import numpy as np
import torch

from benchmarks.report import emit
from rlff.agent import compiled_step, ppo
from rlff.training.build import env_specs, make_agent, make_learner
from rlff.training.config import resolve


def _rig(config):
  """(learner, synthetic batch): the learner as training builds it, random data."""
  config = resolve(config)
  obs_dim, act_dim = env_specs(config.task)
  learner = make_learner(config, make_agent(config, obs_dim, act_dim), obs_dim, act_dim, 1000)
  n = config.ppo.num_envs * config.ppo.unroll_length
  generator = torch.Generator().manual_seed(0)
  batch = {"observation": torch.randn(n, obs_dim, generator=generator),
           "action": torch.randn(n, act_dim, generator=generator),
           "log_prob": torch.randn(n, generator=generator) - act_dim,
           "advantage": torch.randn(n, generator=generator),
           "return": torch.randn(n, generator=generator)}
  return learner, batch


def _seconds(learner, batch, epochs: int, num_minibatches: int) -> float:
  """Seconds of one `ppo.update` call with the learner's agent, optimizer and step."""
  c = learner.config
  start = time.perf_counter()
  ppo.update(learner.agent, learner.optimizer, batch, epochs=epochs,
             num_minibatches=num_minibatches, clip_eps=c.clip_eps, value_coef=c.value_coef,
             entropy_coef=c.entropy_coef, max_grad_norm=c.max_grad_norm,
             generator=torch.Generator().manual_seed(0), step=learner.minibatch_step)
  return time.perf_counter() - start


def step_seconds(config, repeats: int, min_steps: int = 40) -> dict[int, float]:
  """Seconds per minibatch step of the config's update by minibatch size."""
  learner, batch = _rig(config)
  n = batch["return"].shape[0]
  counts = [k for k in (2**i for i in range(12)) if n % k == 0 and n // k >= 128]

  def per_step(k: int) -> float:
    epochs = max(1, min_steps // k)
    return _seconds(learner, batch, epochs, k) / (epochs * k)

  for k in counts:  # Warm-up: allocator, first calls.
    per_step(k)
  times = {k: [] for k in counts}
  for _ in range(repeats):  # Alternating, so drift on a shared host hits every size alike.
    for k in counts:
      times[k].append(per_step(k))
  return {n // k: float(np.median(v)) for k, v in times.items()}


def against(configs: list, repeats: int) -> list[float]:
  """Seconds of each config's whole update (its epochs and minibatches, on its own
  runtime.learner_threads), the configs alternating, after one warm-up call each."""
  rigs = [_rig(config) for config in configs]
  threads = [resolve(config).runtime.learner_threads for config in configs]

  def seconds_of(rig, num_threads):
    learner, batch = rig
    torch.set_num_threads(num_threads)  # Each config's own, as training sets it.
    try:
      return _seconds(learner, batch, learner.config.epochs, learner.config.num_minibatches)
    finally:
      torch.set_num_threads(1)

  for rig, num_threads in zip(rigs, threads):  # Warm-up.
    seconds_of(rig, num_threads)
  times = [[] for _ in rigs]
  for _ in range(repeats):
    for rig, num_threads, seconds in zip(rigs, threads, times):
      seconds.append(seconds_of(rig, num_threads))
  return [float(np.median(seconds)) for seconds in times]


class Option(typing.NamedTuple):
  """One way of running the update in `options`."""

  minibatches: int
  threads: int = 1
  foreach_adam: bool = False   # Adam's `foreach` form instead of the fused one training uses.
  compiled_loss: bool = False  # torch.compile of the minibatch loss alone.
  compiled_step: bool = False  # The whole minibatch step compiled (runtime.compiled_update).


def _options(config) -> dict[str, Option]:
  k = config.ppo.num_minibatches
  batch_size = config.ppo.num_envs * config.ppo.unroll_length
  options = {"as_trained": Option(minibatches=k),
             "foreach_adam": Option(minibatches=k, foreach_adam=True),
             "two_threads": Option(minibatches=k, threads=2),
             "compiled": Option(minibatches=k, compiled_loss=True),
             "compiled_two_threads": Option(minibatches=k, threads=2, compiled_loss=True),
             "compiled_step": Option(minibatches=k, compiled_step=True)}
  for minibatches in (2 * k, k // 2):
    if minibatches >= 1 and batch_size % minibatches == 0:
      for threads in (1, 2):
        options[f"{threads}_threads_{batch_size // minibatches}_rows"] = Option(
            minibatches=minibatches, threads=threads)
  return options


def options(config, repeats: int) -> dict[str, float]:
  """Seconds of the config's whole update under each public torch option, alternating (the
  module docstring lists them; `<threads>_threads_<rows>_rows` is the measurement behind
  runtime.layout's rows-per-thread rule)."""
  compiled = torch.compile(ppo.minibatch_loss, dynamic=False)
  chosen = _options(config)
  rigs = {}
  for name, option in chosen.items():
    learner, batch = _rig(config)
    if option.foreach_adam:
      learner.optimizer = torch.optim.Adam(learner.agent.parameters(),
                                           lr=config.ppo.learning_rate, eps=1e-5, foreach=True)
    learner.minibatch_step = (compiled_step.CompiledStep() if option.compiled_step
                              else ppo.autograd_step)
    rigs[name] = learner, batch

  def seconds_of(name):
    option = chosen[name]
    learner, batch = rigs[name]
    torch.set_num_threads(option.threads)
    patch = mock.patch.object(ppo, "minibatch_loss", compiled) if option.compiled_loss else (
        contextlib.nullcontext())
    try:
      with patch:
        return _seconds(learner, batch, config.ppo.epochs, option.minibatches)
    finally:
      torch.set_num_threads(1)

  for name in chosen:  # Warm-up (and compilation).
    seconds_of(name)
    seconds_of(name)
  times = {name: [] for name in chosen}
  for _ in range(repeats):
    for name in chosen:
      times[name].append(seconds_of(name))
  return {name: float(np.median(t)) for name, t in times.items()}


def emit_options(task: str, seconds: dict[str, float]) -> None:
  for name, value in seconds.items():
    base = name.replace("2_threads", "1_threads") if name.endswith("_rows") else "as_trained"
    emit(name="update_option", task=task, option=name, update_seconds=round(value, 5),
         speedup=round(seconds[base] / value, 3), against=base)


def emit_steps(config, seconds_by_size: dict[int, float]) -> None:
  size = config.ppo.num_envs * config.ppo.unroll_length // config.ppo.num_minibatches
  for samples, seconds in sorted(seconds_by_size.items()):
    emit(name="update_step", task=config.task, minibatch=samples,
         ms_per_step=round(seconds * 1e3, 3))
  fitted = sorted(s for s in seconds_by_size if s <= size)
  slope, fixed = np.polyfit(fitted, [seconds_by_size[s] * 1e3 for s in fitted], 1)
  full = seconds_by_size[size] * 1e3
  extra = {}
  if size // 2 in seconds_by_size:
    extra["half_minibatch_ratio"] = round(seconds_by_size[size // 2] * 1e3 / full, 3)
  emit(name="update_cost", task=config.task, minibatch=size, ms_per_step=round(full, 3),
       fixed_ms=round(fixed, 3), ms_per_1000_samples=round(slope * 1e3, 3),
       arithmetic_share=round(slope * size / full, 3), fitted_sizes=fitted,
       update_seconds=round(full * config.ppo.epochs * config.ppo.num_minibatches / 1e3, 4),
       **extra)
