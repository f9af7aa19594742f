"""Other libraries' figures beside rlff's, for `launch/bench.py --peers`:

  peer_envpool   EnvPool's batch of the task (its C++ port), one actor's number of environments
                 on one thread, random actions, with `ratio_to_raw_mj_step` and `ratio_to_batch`
                 (rlff's batch over EnvPool's: < 1 where EnvPool is faster);
  peer_sb3_train Stable-Baselines3 PPO end to end at rlff's PPO settings, one environment process
                 per core, with `ratio_to_env_step`.

Neither is a dependency of rlff. Each figure is measured only where its library is installed
(`pip install envpool stable-baselines3`, and `shimmy[dm-control]` for SB3 on a dm_control
task); otherwise the figure says why it is missing, so a run's output always has the same names.
"""

import importlib.util
import os
import time

import numpy as np

from benchmarks.report import emit
from rlff.envs import is_gymnasium


def envpool_id(task: str) -> str:
  """EnvPool's name for a task: Gymnasium ids are its own; `walker-walk` is `WalkerWalk-v1`."""
  if is_gymnasium(task):
    return task
  return "".join(part.capitalize() for part in task.split("-")) + "-v1"


def _missing(*modules: str) -> str | None:
  for module in modules:
    if importlib.util.find_spec(module) is None:
      return f"{module} is not installed"
  return None


def envpool_steps_per_second(task: str, seconds: float, num_envs: int) -> float | str:
  """Steps/s of one EnvPool batch of `num_envs` environments on one thread (auto-reset,
  uniform random actions), or the reason there is no figure."""
  reason = _missing("envpool")
  if reason:
    return reason
  import envpool
  name = envpool_id(task)
  if name not in envpool.list_all_envs():
    return f"EnvPool has no {name}"
  env = envpool.make(name, env_type="gymnasium", num_envs=num_envs, num_threads=1, seed=0)
  space = env.action_space
  actions = np.random.default_rng(0).uniform(
      space.low, space.high, size=(64, num_envs) + space.shape).astype(space.dtype)
  env.reset()
  for i in range(8):  # Warm-up.
    env.step(actions[i])
  steps, i, start = 0, 0, time.perf_counter()
  while time.perf_counter() - start < seconds:
    env.step(actions[i % len(actions)])
    steps, i = steps + num_envs, i + 1
  return steps / (time.perf_counter() - start)


def _sb3_env_factory(task: str):
  """A Gymnasium environment of the task: its own for Gymnasium ids, shimmy's adapter of the
  dm_control task otherwise (observations flattened, as rlff flattens them)."""
  import gymnasium as gym
  if is_gymnasium(task):
    return lambda: gym.make(task)

  def make():
    import shimmy
    gym.register_envs(shimmy)
    return gym.wrappers.FlattenObservation(gym.make(f"dm_control/{task}-v0"))
  return make


def sb3_train_steps_per_second(task: str, steps: int, ppo_config) -> float | str:
  """Stable-Baselines3 PPO end to end with rlff's PPO settings (one environment process per
  core, the same batch, minibatch, epochs, learning rate and (64, 64) tanh networks), or the
  reason there is no figure."""
  reason = _missing("stable_baselines3") or (None if is_gymnasium(task) else _missing("shimmy"))
  if reason:
    return reason
  import torch
  from stable_baselines3 import PPO
  from stable_baselines3.common.env_util import make_vec_env
  from stable_baselines3.common.vec_env import SubprocVecEnv
  torch.set_num_threads(1)
  envs = os.cpu_count() or 1
  batch = ppo_config.num_envs * ppo_config.unroll_length
  vec_env = make_vec_env(_sb3_env_factory(task), n_envs=envs, vec_env_cls=SubprocVecEnv,
                         vec_env_kwargs={"start_method": "spawn"})
  try:
    model = PPO("MlpPolicy", vec_env, n_steps=batch // envs,
                batch_size=batch // ppo_config.num_minibatches, n_epochs=ppo_config.epochs,
                learning_rate=ppo_config.learning_rate, gamma=ppo_config.gamma,
                gae_lambda=ppo_config.gae_lambda, clip_range=ppo_config.clip_eps,
                max_grad_norm=ppo_config.max_grad_norm, device="cpu", seed=0, verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    return model.num_timesteps / (time.perf_counter() - start)
  finally:
    vec_env.close()


def emit_envpool(task: str, figures: dict, num_envs: int, seconds: float) -> None:
  sps = envpool_steps_per_second(task, seconds, num_envs)
  if isinstance(sps, str):
    emit(name="peer_envpool", task=task, skipped=sps)
    return
  emit(name="peer_envpool", task=task, envpool_id=envpool_id(task), envs=num_envs, threads=1,
       sps=round(sps, 1), ratio_to_raw_mj_step=round(sps / figures["raw_mj_step"], 3),
       ratio_to_batch=round(figures["batch"] / sps, 3))


def emit_sb3(config, bare: float, steps: int) -> None:
  sps = sb3_train_steps_per_second(config.task, steps, config.ppo)
  if isinstance(sps, str):
    emit(name="peer_sb3_train", task=config.task, skipped=sps)
    return
  emit(name="peer_sb3_train", task=config.task, envs=os.cpu_count(), steps=steps,
       sps=round(sps, 1), ratio_to_env_step=round(sps / bare, 3))
