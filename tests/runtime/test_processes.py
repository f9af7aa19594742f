"""Actor fault tolerance in the local-process runtime: a killed worker is restarted from its
state at the start of the iteration, so the run samples exactly what it would have sampled."""

import multiprocessing
import os
import pathlib
import shutil
import signal
import tempfile
import threading
import time
from unittest import mock

from absl.testing import absltest

from rlff.training import checkpoint
from rlff.runtime import processes, worker
from rlff.errors import UserError
from rlff.training.train import train
from tests.helpers import read_metrics, tiny_config


def processes_config(**overrides):
  return tiny_config(**{"runtime.kind": "processes", "runtime.num_actors": 2,
                        "checkpoint.every_steps": 0, **overrides})


def kill_a_worker(delay: float = 0.0) -> None:
  """SIGKILLs one actor process now, or `delay` seconds from now (inside the next collect)."""
  worker = multiprocessing.active_children()[-1]

  def kill():
    os.kill(worker.pid, signal.SIGKILL)
  if delay:
    threading.Timer(delay, kill).start()
  else:
    kill()
    worker.join(timeout=10)


def stop_a_worker() -> int:
  """SIGSTOPs one actor process (alive, but it will never answer); its pid."""
  worker = multiprocessing.active_children()[-1]
  os.kill(worker.pid, signal.SIGSTOP)
  return worker.pid


def _dying_worker(conn, *unused):
  """A worker that dies while it starts, before it says it is ready."""
  del conn, unused
  os._exit(3)


class ProcessFaultTest(absltest.TestCase):

  @classmethod
  def setUpClass(cls):
    super().setUpClass()
    cls.straight = tempfile.mkdtemp(prefix="rlff-straight-")
    train(processes_config(), cls.straight, tensorboard=False)
    cls.expected = read_metrics(cls.straight)

  @classmethod
  def tearDownClass(cls):
    shutil.rmtree(cls.straight, ignore_errors=True)
    super().tearDownClass()

  def test_killed_between_iterations_restarts_and_samples_the_same(self):
    run_dir = self.create_tempdir().full_path
    with self.assertLogs("absl", "WARNING") as logs:
      result = train(processes_config(), run_dir, tensorboard=False,
                     callback=lambda row: row["iteration"] == 2 and kill_a_worker())
    self.assertEqual(result["step"], 768)
    self.assertFalse(result["stopped"])
    self.assertTrue(any("died with exit code -9; restarting it from its state at the start of "
                        "this iteration (restart 1 of 3)" in line for line in logs.output),
                    logs.output)
    self.assertEqual(read_metrics(run_dir), self.expected)

  def test_a_stopped_actor_is_ended_within_the_timeout_and_the_run_samples_the_same(self):
    run_dir = self.create_tempdir().full_path
    timeout = 8  # Not less: a loaded machine has taken over 2 s for an evaluation that answers.
    config = processes_config(**{"runtime.actor_timeout_s": float(timeout)})
    stopped = []
    with self.assertLogs("absl", "WARNING") as logs:
      start = time.monotonic()
      result = train(config, run_dir, tensorboard=False,
                     callback=lambda row: row["iteration"] == 2 and stopped.append(stop_a_worker()))
      seconds = time.monotonic() - start
    self.assertEqual(result["step"], 768)
    self.assertIn(f"(pid {stopped[0]}) gave no answer to collect within {timeout} s "
                  "(runtime.actor_timeout_s); ended it with SIGKILL; restarting it from its state "
                  "at the start of this iteration (restart 1 of 3)", "\n".join(logs.output))
    with self.assertRaises(ProcessLookupError):  # Ended for good, not left stopped.
      os.kill(stopped[0], 0)
    self.assertLess(seconds, 60)
    self.assertEqual(read_metrics(run_dir), self.expected)

  def test_killed_inside_a_collect(self):
    run_dir = self.create_tempdir().full_path
    result = train(processes_config(), run_dir, tensorboard=False,
                   callback=lambda row: row["iteration"] in (1, 3) and kill_a_worker(delay=0.005))
    self.assertEqual(result["step"], 768)
    self.assertEqual(read_metrics(run_dir), self.expected)

  def test_a_replacement_that_dies_while_starting_is_one_more_restart(self):
    real_spawn = processes.ProcessRuntime._spawn
    dying = []

    def spawn(runtime, i):
      if dying:
        dying.pop()
        with mock.patch.object(worker, "serve", _dying_worker):
          return real_spawn(runtime, i)
      return real_spawn(runtime, i)

    def callback(row):
      if row["iteration"] == 2:
        dying.append(True)
        kill_a_worker()

    run_dir = self.create_tempdir().full_path
    with mock.patch.object(processes.ProcessRuntime, "_spawn", spawn):
      with self.assertLogs("absl", "WARNING") as logs:
        result = train(processes_config(), run_dir, tensorboard=False, callback=callback)
    self.assertEqual(result["step"], 768)
    text = "\n".join(logs.output)
    self.assertIn("(restart 1 of 3)", text)
    self.assertIn("died with exit code 3; restarting it", text)
    self.assertIn("(restart 2 of 3)", text)
    self.assertEqual(read_metrics(run_dir), self.expected)

  def test_past_the_limit_the_run_stops_with_a_checkpoint(self):
    run_dir = self.create_tempdir().full_path
    config = processes_config(**{"runtime.max_restarts": 1})
    with self.assertRaisesRegex(UserError, r"died with exit code -9; 1 actor restart allowed per "
                                r"run \(runtime.max_restarts\), none left; stopped at step 256 "
                                r"with a checkpoint \(continue with --resume"):
      train(config, run_dir, tensorboard=False,
            callback=lambda row: row["iteration"] in (1, 2) and kill_a_worker())
    self.assertEqual(int(read_metrics(run_dir)[-1]["step"]), 256)
    path = checkpoint.latest(pathlib.Path(run_dir) / "checkpoints")
    self.assertEqual(checkpoint.load(path)["progress"]["step"], 256)
    # The checkpoint is consistent: resuming finishes the run as if nothing had happened.
    train(config, run_dir, resume=True, tensorboard=False)
    self.assertEqual(read_metrics(run_dir), self.expected)

  def test_with_policy_lag_past_the_limit_the_checkpoint_resumes_exactly(self):
    """Wherever the failure lands (sending the next collection, or while it runs during the
    update), the checkpoint holds what the resumed run needs to sample what it would have."""
    config = processes_config(**{"runtime.policy_lag": 1, "runtime.max_restarts": 0,
                                 "eval.every_steps": 0, "eval.early_every_steps": 0})
    straight = self.create_tempdir().full_path
    train(config, straight, tensorboard=False)
    for delay in (0.0, 0.005):
      run_dir = self.create_tempdir().full_path
      with self.assertRaisesRegex(UserError, "none left; stopped at step"):
        train(config, run_dir, tensorboard=False,
              callback=lambda row, d=delay: row["iteration"] == 2 and kill_a_worker(d))
      train(config, run_dir, resume=True, tensorboard=False)
      self.assertEqual(read_metrics(run_dir), read_metrics(straight), f"delay {delay}")


if __name__ == "__main__":
  absltest.main()
