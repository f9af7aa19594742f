"""The helper process of runtime.learner_processes=2: the same update as one process bit for
bit, a dead helper replaced with the same numbers, and close ending it."""

import copy
import threading
import time

import torch
from absl.testing import absltest

from rlff.agent import gradient_helper, ppo_numpy
from tests.agent.test_ppo_numpy import _SETTINGS, _agent, _batch


class HelperTest(absltest.TestCase):
  """runtime.learner_processes=2: a helper process computes the second half of each minibatch."""

  def _run(self, update, agent, batch, updates=2, before_update=None, epochs=2):
    agent = copy.deepcopy(agent)
    optimizer = torch.optim.Adam(agent.parameters(), lr=3e-3, eps=1e-5, fused=True)
    generator = torch.Generator().manual_seed(0)
    metrics = []
    for i in range(updates):
      if before_update is not None:
        before_update(i)
      metrics.append(update(agent, optimizer, batch, epochs=epochs, num_minibatches=4,
                            generator=generator, **_SETTINGS))
    return agent, metrics

  def test_the_same_update_on_two_processes_and_close_ends_the_helper(self):
    agent = _agent()
    batch = _batch(agent)
    two = ppo_numpy.Update(gradient_helper.TwoProcesses())
    self.addCleanup(two.close)
    a, metrics_a = self._run(ppo_numpy.Update(), agent, batch)
    b, metrics_b = self._run(two, agent, batch,
                             before_update=lambda i: i and two.split.wait_until_ready())
    self.assertTrue(two.split.alive)
    self.assertEqual(two.split.served, 8)  # The second update's 2 x 4 minibatches.
    for p, q in zip(a.parameters(), b.parameters()):
      torch.testing.assert_close(q, p, rtol=0, atol=0)  # The same halves, summed alike.
    self.assertEqual(metrics_a, metrics_b)
    process = two.split._process
    two.close()
    self.assertFalse(process.is_alive())
    self.assertEqual(process.exitcode, 0)

  def _killed_as_alive(self, kill, updates: int, epochs: int) -> tuple:
    """Runs `updates` updates with a helper that serves every one after the first, and again
    with `kill(i, split)` called before update i: the same numbers, bit for bit. Returns the
    two splits."""
    agent = _agent()
    batch = _batch(agent)
    alive, killed = (ppo_numpy.Update(gradient_helper.TwoProcesses()) for _ in range(2))
    self.addCleanup(alive.close)
    self.addCleanup(killed.close)
    a, metrics_a = self._run(alive, agent, batch, updates,
                             lambda i: i and alive.split.wait_until_ready(), epochs)
    with self.assertLogs(level="WARNING") as logs:
      b, metrics_b = self._run(killed, agent, batch, updates, lambda i: kill(i, killed.split),
                               epochs)
    self.assertIn("gradient helper process died", logs.output[0])
    self.assertFalse(killed.split.alive)
    for p, q in zip(a.parameters(), b.parameters()):
      torch.testing.assert_close(q, p, rtol=0, atol=0)  # Bit for bit.
    self.assertEqual(metrics_a, metrics_b)
    return alive.split, killed.split

  def test_a_dead_or_starting_helper_changes_nothing_but_the_speed(self):
    """Updates 2 and 3 computed by the helper, by the learner after the helper was killed, and
    (update 1) by the learner while the helper starts: the same numbers."""
    def kill_after_first(i, split):
      if i == 1:
        self.assertTrue(split.wait_until_ready())
        split._process.kill()
        split._process.join()
    alive, _ = self._killed_as_alive(kill_after_first, updates=3, epochs=2)
    self.assertEqual(alive.served, 16)

  def test_a_helper_dying_during_an_update_changes_nothing_but_the_speed(self):
    """The helper killed after serving a few steps of an update: the learner takes over its
    half for the rest of that update, with the same numbers as a helper that served it all."""
    def kill_during_second(i, split):
      if i == 1:
        self.assertTrue(split.wait_until_ready())
        def kill():
          while split.served < 3:
            time.sleep(1e-4)
          split._process.kill()
        threading.Thread(target=kill, daemon=True).start()
    alive, killed = self._killed_as_alive(kill_during_second, updates=2, epochs=30)
    self.assertEqual(alive.served, 30 * 4)
    self.assertBetween(killed.served, 3, 30 * 4 - 1)  # Died partway through the update.


if __name__ == "__main__":
  absltest.main()
