"""dm_env's own conformance suite (`dm_env.test_utils.EnvironmentTestMixin`) on rlff's
environments: the eight tasks, each in both sparse modes, and dm_control's natively sparse
tasks of the failures benchmark (dense reward only: their reward is already sparse), as
`make_environment` builds them.

The mixin checks that every step is a `dm_env.TimeStep` that conforms to the specs, that FIRST
has no reward or discount, and that FIRST comes after LAST and only then; the action sequence
is 2,100 random actions, enough to end a 1,000-step episode twice (and a Gymnasium episode that
falls many times).
"""

import numpy as np
from absl.testing import absltest
from dm_env import test_utils

from rlff.envs import make_environment

TASKS = ("cheetah-run", "hopper-hop", "humanoid-walk", "walker-walk",
         "HalfCheetah-v5", "Hopper-v5", "Humanoid-v5", "Walker2d-v5")
SETTINGS = {"dense": (1, "accumulate"), "accumulate15": (15, "accumulate"),
            "sample10": (10, "sample")}
NATIVELY_SPARSE = ("cartpole-swingup_sparse", "acrobot-swingup_sparse", "ball_in_cup-catch")


class _Conformance(test_utils.EnvironmentTestMixin):
  task, alpha, mode = "", 1, "accumulate"

  def make_object_under_test(self):
    return make_environment(self.task, seed=3, alpha=self.alpha, sparse_mode=self.mode)

  def make_action_sequence(self):
    spec = self.environment.action_spec()
    rng = np.random.default_rng(0)
    for _ in range(2100):
      yield rng.uniform(spec.minimum, spec.maximum).astype(spec.dtype)


_CASES = [(task, setting) for task in TASKS for setting in SETTINGS]
_CASES += [(task, "dense") for task in NATIVELY_SPARSE]
for _task, _setting in _CASES:
  _alpha, _mode = SETTINGS[_setting]
  _name = f"{_task.replace('-', '_')}_{_setting}_ConformanceTest"
  globals()[_name] = type(_name, (_Conformance, absltest.TestCase),
                          {"task": _task, "alpha": _alpha, "mode": _mode})


if __name__ == "__main__":
  absltest.main()
