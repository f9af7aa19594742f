"""Scheduling within a run: periodic events, and the progress line's ETA."""

from absl.testing import absltest

from rlff.experiments.schedule import Progress, ProgressLine, advance, due, duration


class ScheduleTest(absltest.TestCase):

  def test_due_and_advance(self):
    self.assertFalse(due(4096, 0, 0))  # every = 0: never.
    self.assertTrue(due(4096, 0, 50_000))
    self.assertFalse(due(4096, 50_000, 50_000))
    self.assertEqual(advance(4096, 0, 50_000), 50_000)
    self.assertEqual(advance(151_552, 150_000, 50_000), 200_000)  # Passes one boundary.
    self.assertEqual(advance(260_000, 150_000, 50_000), 300_000)  # Passes several.
    self.assertEqual(advance(10, 7, 0), 7)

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
