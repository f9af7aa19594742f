"""Sparse reward: the dense reward r_t is hidden and delivered only every `alpha` steps.

Modes:
  accumulate  the sum of the dense rewards of each window of exactly alpha steps is delivered on
              the window's last step; what has accumulated is delivered on the episode's last
              step. Sparse return == dense return, and alpha = 1 is the dense environment.
  sample      only the instantaneous reward of every alpha-th step is delivered.
Steps are dm_env's own `TimeStep`s, so anything written for dm_env (its conformance suite,
Acme's wrappers, an `isinstance` check) takes them. The dense reward of the latest step is the
wrapper's `dense_reward`, read after `step` by whoever needs it (the batch, for logging and for
methods defined on it such as GAIL): a TimeStep has exactly dm_env's four fields, and the dense
reward is not an observation, nor a second reward the agent may see.
"""

import dm_env
import numpy as np

from rlff.envs.wrapper import EnvironmentWrapper
from rlff.errors import UserError

MODES = ("accumulate", "sample")


def check_sparsity(alpha, mode: str) -> None:
  """The one check of the sparsity settings (configs and the wrapper both call it)."""
  if isinstance(alpha, bool) or not isinstance(alpha, int) or alpha < 1:
    raise UserError(f"alpha must be an integer >= 1, got {alpha!r}")
  if mode not in MODES:
    raise UserError(f"sparse_mode must be one of {', '.join(MODES)}, got {mode!r}")


def sparse_reward(dense: float, accumulated: float, step_in_episode: int, alpha: int,
                  mode: str, last: bool) -> tuple[float, float]:
  """Reward to deliver for this step and the new accumulator; `step_in_episode` counts from 1."""
  window_end = step_in_episode % alpha == 0
  if mode == "sample":
    return (dense if window_end else 0.0), 0.0
  accumulated += dense
  if window_end or last:
    return accumulated, 0.0
  return 0.0, accumulated


def sparse_rewards(dense: np.ndarray, accumulated: np.ndarray, steps_in_episode: np.ndarray,
                   alpha: int, mode: str, last: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
  """`sparse_reward` over a batch of environments (arrays [B]): the rewards to deliver and the
  new accumulators. The same float64 arithmetic, so the same values as the scalar form."""
  window_end = steps_in_episode % alpha == 0
  if mode == "sample":
    return np.where(window_end, dense, 0.0), np.zeros_like(accumulated)
  accumulated = accumulated + dense
  deliver = window_end | last
  return np.where(deliver, accumulated, 0.0), np.where(deliver, 0.0, accumulated)


class SparseReward(EnvironmentWrapper):
  """Delivers the environment's reward every `alpha` steps (see module docstring)."""

  def __init__(self, environment: dm_env.Environment, alpha: int, mode: str = "accumulate"):
    super().__init__(environment)
    check_sparsity(alpha, mode)
    self.alpha, self.mode = alpha, mode
    self._accumulated, self._steps = 0.0, 0
    self.dense_reward = 0.0  # The dense reward of the latest step (0 after a reset).

  def reset(self) -> dm_env.TimeStep:
    self._accumulated, self._steps, self.dense_reward = 0.0, 0, 0.0
    return self.environment.reset()

  def step(self, action) -> dm_env.TimeStep:
    timestep = self.environment.step(action)
    if timestep.first():  # The inner environment auto-reset after a LAST step.
      self._accumulated, self._steps, self.dense_reward = 0.0, 0, 0.0
      return timestep
    self._steps += 1
    self.dense_reward = float(timestep.reward)
    reward, self._accumulated = sparse_reward(self.dense_reward, self._accumulated, self._steps,
                                              self.alpha, self.mode, timestep.last())
    return timestep._replace(reward=reward)

  @property
  def counters(self) -> tuple[int, float]:
    """(steps into the episode, reward accumulated and not yet delivered): the wrapper's own
    state, which a batch that steps many environments' physics at once keeps while it steps
    (SparseRewardBatch) and hands back with `set_counters`."""
    return self._steps, self._accumulated

  def set_counters(self, steps: int, accumulated: float) -> None:
    self._steps, self._accumulated = int(steps), float(accumulated)

  def save(self) -> dict:
    return {"inner": self.environment.save(), "accumulated": self._accumulated,
            "steps": self._steps}  # dense_reward is the latest step's output, not state.

  def restore(self, state: dict) -> None:
    self.environment.restore(state["inner"])
    self._accumulated = float(state["accumulated"])
    self._steps = int(state["steps"])


class SparseRewardBatch:
  """SparseReward's vectorized form, for a batch that steps many environments' physics at
  once (rlff.envs.batched): given the run's sparsity (alpha, mode) by whoever builds the batch,
  the same counters as arrays [B], the same arithmetic (`sparse_rewards`). The wrappers stay
  the record of each environment's counters: `pull` reads them (SparseReward.counters) after a
  reset or a restore, `push` hands them back before a state is saved."""

  def __init__(self, wrappers: list, alpha: int, mode: str):
    check_sparsity(alpha, mode)
    self.wrappers, self.alpha, self.mode = list(wrappers), alpha, mode
    if any((w.alpha, w.mode) != (alpha, mode) for w in self.wrappers):
      raise ValueError(f"a batch's environments must share its alpha={alpha} and "
                       f"sparse_mode={mode}")
    self.steps = np.zeros(len(self.wrappers), np.int64)
    self.accumulated = np.zeros(len(self.wrappers), np.float64)
    self.pull(range(len(self.wrappers)))

  def pull(self, indices) -> None:
    for i in indices:
      self.steps[i], self.accumulated[i] = self.wrappers[i].counters

  def push(self) -> None:
    for i, w in enumerate(self.wrappers):
      w.set_counters(self.steps[i], self.accumulated[i])

  def step(self, dense: np.ndarray, last: np.ndarray) -> np.ndarray:
    """The rewards [B] to deliver for one step of every environment (counting it)."""
    self.steps += 1
    reward, self.accumulated = sparse_rewards(dense, self.accumulated, self.steps, self.alpha,
                                              self.mode, last)
    return reward
