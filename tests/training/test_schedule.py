"""Scheduling within a run: periodic events, and the progress line's ETA."""

from absl.testing import absltest

from rlff.training.schedule import (Progress, ProgressLine, advance, due, duration,
                                       next_evaluation)


class ScheduleTest(absltest.TestCase):

  def test_due_and_advance(self):
    self.assertFalse(due(4096, 0, 0))  # every = 0: never.
    self.assertTrue(due(4096, 0, 50_000))
    self.assertFalse(due(4096, 50_000, 50_000))
    self.assertEqual(advance(4096, 0, 50_000), 50_000)
    self.assertEqual(advance(151_552, 150_000, 50_000), 200_000)  # Passes one boundary.
    self.assertEqual(advance(260_000, 150_000, 50_000), 300_000)  # Passes several.
    self.assertEqual(advance(10, 7, 0), 7)

  def _evaluations(self, total, every, early, final, iteration=4096):
    """The steps a run evaluates at, iteration by iteration, as train.py schedules them."""
    steps, step, next_eval = [], 0, 0
    while step < total:
      step += iteration
      if step >= total or due(step, next_eval, every):
        steps.append(step)
        next_eval = next_evaluation(step, total, every, early, final)
    return steps

  def test_evaluations_are_dense_only_over_the_final_stretch(self):
    evals = self._evaluations(1_000_000, 50_000, 100_000, 5)
    self.assertEqual(evals[0], 4096)  # The curve's start.
    # Every 100k before the stretch, every 50k over the last 5 evaluations, the last at the end.
    self.assertEqual([round(s, -5) for s in evals[1:8]], list(range(100_000, 800_000, 100_000)))
    self.assertEqual([s // 50_000 for s in evals[-5:]], [16, 17, 18, 19, 20])
    self.assertEqual(evals[-1], 1_003_520)
    self.assertEqual(len(evals), 13)
    # The last 5 are the ones a dense schedule has: the final return does not change.
    dense = self._evaluations(1_000_000, 50_000, 0, 5)
    self.assertEqual(len(dense), 21)
    self.assertEqual(evals[-5:], dense[-5:])

  def test_early_interval_not_wider_than_every_is_the_dense_schedule(self):
    for early in (0, 20_000, 50_000):
      self.assertEqual(self._evaluations(300_000, 50_000, early, 5),
                       self._evaluations(300_000, 50_000, 0, 5))

  def test_short_run_is_all_final_stretch(self):
    self.assertEqual(self._evaluations(200_000, 50_000, 100_000, 5),
                     self._evaluations(200_000, 50_000, 0, 5))

  def test_eta_is_never_negative(self):
    self.assertEqual(duration(-5), "0:00:00")
    self.assertEqual(duration(3725), "1:02:05")
    line = ProgressLine(total_steps=1000)
    with self.assertLogs("absl", "INFO") as logs:
      line.maybe_log(Progress(step=1024, wall_time=1.0), None, 5.0, force=True)
    self.assertIn("step 1024/1000  1024 steps/s  ETA 0:00:00  train return -  eval return 5.0",
                  logs.output[0])


if __name__ == "__main__":
  absltest.main()


class StopRequestTest(absltest.TestCase):

  def test_a_second_signal_aborts_in_one_line_not_a_traceback(self):
    import os
    import signal

    from rlff.errors import UserError
    from rlff.training.schedule import StopRequest
    with StopRequest() as stop:
      os.kill(os.getpid(), signal.SIGTERM)
      self.assertTrue(stop.requested)
      with self.assertRaisesRegex(UserError, r"^SIGTERM received again: stopped at once; the "
                                  r"newest complete checkpoint is kept \(continue with "
                                  r"--resume\)$"):
        os.kill(os.getpid(), signal.SIGTERM)
