"""One reward function per method: turns a rollout's environment reward into r'(s, a).

Each function reads like its equation (DESIGN.md, "Methods"). It receives the environment
reward already scaled by the learner (`env_reward`) and returns r' with the batch mean of each
term, logged under `reward/*`.
"""

import numpy as np


def ppo_reward(env_reward: np.ndarray, **unused) -> tuple[np.ndarray, dict]:
  """r'(s, a) = r."""
  del unused
  return env_reward, {}


REWARD_FUNCTIONS = {"ppo": ppo_reward}
