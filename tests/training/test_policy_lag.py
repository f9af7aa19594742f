"""runtime.policy_lag = 1: each rollout is collected with the parameters before the previous
update (while it runs), the same samples on every runtime, and a resume continues exactly."""

import pathlib
from unittest import mock

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.learner import Learner
from rlff.training import checkpoint
from rlff.training.train import train
from rlff.runtime import InProcessRuntime
from tests.helpers import assert_resume_is_exact, final_agent_state, read_metrics, tiny_config


def lagged(**overrides):
  return tiny_config(**{"runtime.policy_lag": 1, **overrides})


def assert_same_agent(test, a, b):
  for key in a:
    torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)


class PolicyLagTest(absltest.TestCase):

  def parameters_seen(self, config):
    """(the parameters of each collect, the parameters each update starts from)."""
    real_collect, real_step = InProcessRuntime.collect, Learner.step
    collected, updated = [], []

    def collect(runtime, variables):
      collected.append(variables.copy())
      return real_collect(runtime, variables)

    def step(learner, rollout):
      updated.append(learner.policy_variables())
      return real_step(learner, rollout)

    with mock.patch.object(InProcessRuntime, "collect", collect), \
        mock.patch.object(Learner, "step", step):
      train(config, self.create_tempdir().full_path, tensorboard=False)
    return collected, updated

  def test_each_rollout_is_collected_with_the_parameters_before_the_previous_update(self):
    collected, updated = self.parameters_seen(lagged())
    self.assertLen(updated, 6)
    self.assertLen(collected, 6)  # None collected past the run's end.
    np.testing.assert_array_equal(collected[0], updated[0])  # The first, before any update.
    for j in range(1, 6):
      np.testing.assert_array_equal(collected[j], updated[j - 1], err_msg=f"rollout {j}")
      self.assertFalse(np.array_equal(updated[j], updated[j - 1]))
    collected, updated = self.parameters_seen(tiny_config())  # Synchronous: no lag.
    for j in range(6):
      np.testing.assert_array_equal(collected[j], updated[j], err_msg=f"rollout {j}")

  def test_the_same_samples_on_the_process_runtime(self):
    inprocess, processes = self.create_tempdir().full_path, self.create_tempdir().full_path
    train(lagged(), inprocess, tensorboard=False)
    train(lagged(**{"runtime.kind": "processes"}), processes, tensorboard=False)
    self.assertEqual(read_metrics(inprocess), read_metrics(processes))
    assert_same_agent(self, final_agent_state(inprocess), final_agent_state(processes))
    synchronous = self.create_tempdir().full_path
    train(tiny_config(), synchronous, tensorboard=False)
    self.assertNotEqual(read_metrics(inprocess), read_metrics(synchronous))

  def test_resume_is_exact(self):
    def stopped(run_dir):
      state = checkpoint.load(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints"))
      self.assertEqual(state["progress"]["step"], 384)
      self.assertEqual(tuple(state["ahead"]["rollout"]["observation"].shape), (32, 4, 5))
    assert_resume_is_exact(self, lagged(), stopped)

  def test_a_finished_run_extended_learns_what_a_longer_run_learns(self):
    fixed = {"ppo.anneal_lr": False}  # An annealed rate depends on the run's length.
    longer = self.create_tempdir().full_path
    train(lagged(steps=1024, **fixed), longer, tensorboard=False)
    extended = self.create_tempdir().full_path
    train(lagged(**fixed), extended, tensorboard=False)
    state = checkpoint.load(checkpoint.latest(pathlib.Path(extended) / "checkpoints"))
    self.assertIsNone(state["ahead"]["rollout"])  # Nothing collected past the end ...
    self.assertIsNotNone(state["ahead"]["variables"])  # ... but what to collect it with.
    train(lagged(steps=1024, **fixed), extended, resume=True, tensorboard=False)
    assert_same_agent(self, final_agent_state(longer), final_agent_state(extended))
    losses = lambda d: [r["loss/policy"] for r in read_metrics(d)]
    self.assertEqual(losses(longer), losses(extended))


if __name__ == "__main__":
  absltest.main()
