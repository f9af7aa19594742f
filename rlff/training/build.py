"""Building a run's parts from its (resolved) config: the agent, the actors' plan, the
learner with its method. The train loop, benchmarks and tools that read runs all build here.

Every seed depends only on the run seed and an environment's index, so where the actors run
(and how many there are) does not change what is sampled.
"""

import functools
import math

import torch
from absl import logging

from rlff import fields
from rlff.agent import adam_step, compiled_step, ppo
from rlff.agent.actor import build_actor
from rlff.agent.learner import Learner
from rlff.agent.networks import Agent
from rlff.failures import fields as failure_fields
from rlff.failures import reference
from rlff.envs import make_batch, make_environment
from rlff.errors import UserError
from rlff.methods import registry
from rlff.failures.own_episodes import OwnFailures
from rlff.methods.relabeller import make_relabeller
from rlff.failures.relative import RelativeFailures
from rlff.runtime import ActorPlan


def make_agent(config, obs_dim: int, act_dim: int) -> Agent:
  n = config.network
  return Agent(obs_dim, act_dim, tuple(n.policy_hidden), tuple(n.value_hidden), n.activation,
               n.init_log_std, state_dependent_std=n.state_dependent_std,
               normalize_observations=n.normalize_observations)


def task_environment(task: str):
  """One environment of the task, the one a run reads its sizes from and checks its reference
  files against (built once: a Gymnasium or humanoid task takes a while to build)."""
  return make_environment(task, seed=0)


def dims_of(env) -> tuple[int, int]:
  """(observation size, action size) of an environment's flat observation and action."""
  return env.observation_spec().shape[0], env.action_spec().shape[0]


def env_specs(task: str) -> tuple[int, int]:
  """(observation size, action size) of the task's flat observation and action."""
  env = task_environment(task)
  dims = dims_of(env)
  env.close()
  return dims


def eval_task(config) -> str:
  """The task a run is judged on: eval.task where set (a dense twin judged on its sparse
  task), the training task otherwise."""
  return config.eval.task or config.task


def check_eval_task(config, dims: tuple[int, int]) -> None:
  """eval.task must take the training task's observations and actions (a twin)."""
  if not config.eval.task or config.eval.task == config.task:
    return
  env = task_environment(config.eval.task)
  eval_dims = dims_of(env)
  env.close()
  if eval_dims != dims:
    raise UserError(f"eval.task={config.eval.task} has observation and action sizes "
                    f"{eval_dims}, {config.task} has {dims}: it cannot judge this run's policy")


def env_seeds(config) -> list[int]:
  """The seed of each training environment, by index."""
  return [config.seed * 10_000 + i for i in range(config.ppo.num_envs)]


def actor_plan(config, obs_dim: int, act_dim: int) -> ActorPlan:
  """Splits config.ppo.num_envs over config.runtime.num_actors, as consecutive environments."""
  num_envs, num_actors = config.ppo.num_envs, config.runtime.num_actors
  sizes = [num_envs // num_actors + (i < num_envs % num_actors) for i in range(num_actors)]
  make_envs = functools.partial(make_batch, config.task, alpha=config.alpha,
                                sparse_mode=config.sparse_mode,
                                terminate_when_unhealthy=config.gym.terminate_when_unhealthy)
  make = functools.partial(make_agent, config, obs_dim, act_dim)
  # Its own reward, undelayed (alpha 1): the training task's dense one, or eval.task's.
  make_eval_envs = functools.partial(make_batch, eval_task(config), alpha=1)
  seeds, recipes, start = env_seeds(config), [], 0
  for size in sizes:
    recipes.append(functools.partial(build_actor, make_envs, make, seeds[start:start + size],
                                     make_eval_envs))
    start += size
  return ActorPlan(tuple(recipes), tuple(sizes), config.ppo.unroll_length, obs_dim, act_dim)


def reference_tensors(config, env=None):
  """The method's reference set as (observations, actions) tensors, or None; loaded and
  validated against the task (`env`, one of its environments) before any training."""
  if not reference_kind_needed(config):  # No method data, or failures from the run alone.
    return None
  data = reference.load(registry.get(config.method).reference, config, env)
  return (torch.from_numpy(data.observations.copy()), torch.from_numpy(data.actions.copy()))


def own_failures(config, tensors, env=None) -> OwnFailures | None:
  """With failures.own_episodes: the buffer the run's failed episodes enter, starting as the
  failure set `tensors`; an episode fails below own_margin x the expert set's mean return."""
  if not config.failures.own_episodes:
    return None
  expert_mean = float(reference.expert_demonstrations(config, env).episode_returns().mean())
  return OwnFailures(tensors[0].numpy(), tensors[1].numpy(), config.ppo.num_envs,
                     config.failures.own_margin * expert_mean)


def reference_kind_needed(config) -> bool:
  """Whether the run reads reference data from files or the shipped sets (not for failures
  relative to the run, nor for a method whose set is the run's own best episodes)."""
  kind = registry.get(config.method).reference
  return kind in reference.LOADERS and not config.failures.relative


def relative_failures(config, obs_dim: int, act_dim: int) -> RelativeFailures | None:
  """With failures.relative: the window of the run's recent episodes both of D's classes are
  drawn from."""
  if not config.failures.relative:
    return None
  return RelativeFailures(obs_dim, act_dim, config.ppo.num_envs, seed=config.seed,
                          **fields.values_of(config.failures, failure_fields.RELATIVE))


def make_learner(config, agent: Agent, obs_dim: int, act_dim: int,
                 total_iterations: int, env=None, compile_may_fall_back: bool = False) -> Learner:
  """The learner, handed config.method as the object that relabels its reward; `env`, an
  environment of the task the run already has, is what its reference files are checked
  against (one is built where it is None and the method needs data). With
  runtime.compiled_update its step, and the steps of the method's own networks, are compiled
  (`compile_or_fall_back`)."""
  if env is None and reference_kind_needed(config):
    env = task_environment(config.task)
  tensors = reference_tensors(config, env)

  def relabeller(loss_step):  # The method's networks step as PPO's does: compiled or eager.
    return make_relabeller(
        config.method, config.shaping.to_dict(), config.discriminator, obs_dim, act_dim,
        seed=config.seed, reference=tensors, network_config=config.network,
        ppo_config=config.ppo, own_failures=own_failures(config, tensors, env),
        relative=relative_failures(config, obs_dim, act_dim), loss_step=loss_step)

  compiled = config.runtime.compiled_update
  learner = Learner(agent, config.ppo, config.ppo.num_envs, total_iterations,
                    relabeller(compiled_step.LossStep if compiled else adam_step.eager),
                    seed=config.seed,
                    minibatch_step=compiled_step.CompiledStep() if compiled else ppo.autograd_step)
  if compiled and not compile_or_fall_back(config, learner, obs_dim, act_dim,
                                           compile_may_fall_back):
    learner.relabeller = relabeller(adam_step.eager)  # Nothing of it has run yet.
  return learner


def _check_compiler_cache(config, may_fall_back: bool) -> None:
  """Where torch's cache directory cannot be made, an update the layout chose to compile falls
  back to the eager one (warned once) and torch gets a private cache directory, which even the
  eager update's Adam needs; an update the config asked to compile stops the run in one line."""
  problem = compiled_step.cache_dir_problem()
  if problem is None:
    return
  if config.runtime.compiled_update and not may_fall_back:
    raise UserError(f"runtime.compiled_update=true: {problem}; set TORCHINDUCTOR_CACHE_DIR to a "
                    "directory that can be made, or unset runtime.compiled_update")
  try:
    private = compiled_step.use_private_cache_dir()
  except OSError as e:
    raise UserError(f"{problem}, and no temporary directory can be made either ({e.strerror}): "
                    "set TORCHINDUCTOR_CACHE_DIR to a writable directory") from None
  if config.runtime.compiled_update:
    logging.warning("runtime.compiled_update: %s; the run goes on with the eager update, the "
                    "same math (torch's cache: %s)", problem, private)
    config.runtime.compiled_update = False


def compile_or_fall_back(config, learner: Learner, obs_dim: int, act_dim: int,
                         may_fall_back: bool) -> bool:
  """Compiles the learner's step now. Where compilation cannot happen here and the layout chose
  it (`may_fall_back`), the run warns once and goes on with the eager update, the same math,
  and config.runtime.compiled_update becomes false, which the run records (and False is
  returned, for the caller to make the method's steps eager too); where the config asked for
  it, the run stops in one line."""
  p = config.ppo
  try:
    learner.minibatch_step.compile_now(
        learner.agent, learner.optimizer, p.num_envs * p.unroll_length // p.num_minibatches,
        obs_dim, act_dim, clip_eps=p.clip_eps, value_coef=p.value_coef,
        entropy_coef=p.entropy_coef, max_grad_norm=p.max_grad_norm)
  except Exception as e:  # noqa: BLE001  (the compiler's failures come in many types)
    why = f"{type(e).__name__}: {str(e).strip().splitlines()[0] if str(e).strip() else ''}"
    if not may_fall_back:
      raise UserError(f"runtime.compiled_update=true: the update cannot be compiled here "
                      f"({why[:300]}); unset it to let the run fall back to the eager "
                      "update") from None
    logging.warning("runtime.compiled_update: the update cannot be compiled here (%s); the "
                    "run goes on with the eager update, the same math", why[:300])
    learner.minibatch_step = ppo.autograd_step
    config.runtime.compiled_update = False
    return False
  return True


def learner_for(config, compile_may_fall_back: bool):
  """(learner, (observation size, action size), iterations): its reference data loaded and
  checked against the one environment of the task the run builds for it, its update compiled
  or fallen back (config.runtime.compiled_update then false)."""
  _check_compiler_cache(config, compile_may_fall_back)
  env = task_environment(config.task)
  dims = dims_of(env)
  check_eval_task(config, dims)
  total_iterations = math.ceil(config.steps / (config.ppo.num_envs * config.ppo.unroll_length))
  agent = make_agent(config, *dims)
  learner = make_learner(config, agent, *dims, total_iterations, env, compile_may_fall_back)
  env.close()
  return learner, dims, total_iterations
