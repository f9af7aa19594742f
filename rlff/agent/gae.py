"""Generalized advantage estimation, in numpy alone: the methods' reward math uses it too, and
with it the registry that names that math imports without torch."""

import numpy as np


def gae(reward: np.ndarray, value: np.ndarray, next_value: np.ndarray, discount: np.ndarray,
        last: np.ndarray, gamma: float, lam: float) -> tuple[np.ndarray, np.ndarray]:
  """Generalized advantage estimation over time-major [T, B] arrays.

    delta_t = r_t + gamma * d_t * V(s'_t) - V(s_t)      d_t = 0 only on termination
    A_t     = delta_t + gamma * lam * (1 - last_t) * A_{t+1}

  A time-limit end has d_t = 1: it still bootstraps from the value of its final observation,
  while `last_t` stops the advantage from leaking into the next episode. Returns (A, A + V).
  """
  delta = reward + gamma * discount * next_value - value
  advantage = np.zeros_like(delta)
  running = np.zeros_like(delta[0])
  for t in reversed(range(delta.shape[0])):
    running = delta[t] + gamma * lam * (1.0 - last[t]) * running
    advantage[t] = running
  return advantage, advantage + value
