"""runtime.learner_processes=2 in a run: the helper ends with the run, a resume is exact, and
a run may resume with the other number of learner processes, to the same numbers."""

import multiprocessing
import pathlib
import shutil

import torch
from absl.testing import absltest

from rlff.experiments import checkpoint
from rlff.experiments.train import train
from tests.helpers import read_metrics, tiny_config


def two_processes(**overrides):
  return tiny_config(**{"ppo.backend": "numpy", "runtime.learner_processes": 2, **overrides})


def final_agent_state(run_dir):
  return checkpoint.load(checkpoint.latest(pathlib.Path(run_dir) / "checkpoints"))["learner"]["agent"]


def helpers_alive():
  return [p for p in multiprocessing.active_children() if p.name == "rlff-gradient-helper"]


class LearnerProcessesTest(absltest.TestCase):

  def test_resume_is_exact_and_the_helper_ends_with_the_run(self):
    straight = self.create_tempdir().full_path
    train(two_processes(), straight, tensorboard=False)
    self.assertEqual(helpers_alive(), [])
    interrupted = self.create_tempdir().full_path
    result = train(two_processes(), interrupted, tensorboard=False,
                   callback=lambda row: row["iteration"] == 3)
    self.assertTrue(result["stopped"])
    self.assertEqual(helpers_alive(), [])
    with_one = self.create_tempdir().full_path
    shutil.copytree(interrupted, with_one, dirs_exist_ok=True)
    train(two_processes(), interrupted, resume=True, tensorboard=False)
    self.assertEqual(read_metrics(straight), read_metrics(interrupted))
    for key, value in final_agent_state(straight).items():
      torch.testing.assert_close(final_agent_state(interrupted)[key], value, rtol=0, atol=0)
    # The number of learner processes may change on resume, and changes no number.
    result = train(two_processes(**{"runtime.learner_processes": 1}), with_one, resume=True,
                   tensorboard=False)
    self.assertFalse(result["stopped"])
    self.assertEqual(result["step"], 4 * 32 * 6)
    self.assertEqual(read_metrics(straight), read_metrics(with_one))
    for key, value in final_agent_state(straight).items():
      torch.testing.assert_close(final_agent_state(with_one)[key], value, rtol=0, atol=0)


if __name__ == "__main__":
  absltest.main()
