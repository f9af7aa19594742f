"""What runtimes share: the actors' plan, the restart budget, and the worker runtimes' guards."""

from absl.testing import absltest

from rlff.runtime.base import (ActorFailure, ActorPlan, Patience, RestartBudget, WorkerRuntime,
                               place, split)


class _Worker(WorkerRuntime):

  def __init__(self, plan):
    super().__init__(plan, max_restarts=1)
    self.started, self.pushed = False, None

  def _started(self):
    return self.started

  def _push_states(self, states):
    self.pushed = states

  def _begin(self, variables, command, arguments):
    raise NotImplementedError

  def _end(self):
    raise NotImplementedError

  def begin_collect(self, variables):
    raise NotImplementedError

  def end_collect(self):
    raise NotImplementedError

  def evaluate(self, variables, seeds):
    raise NotImplementedError


class BaseTest(absltest.TestCase):

  def test_plan_ranges(self):
    plan = ActorPlan((None, None, None), (3, 3, 2), 8, 4, 2)
    self.assertEqual(plan.num_envs, 8)
    self.assertEqual(plan.env_ranges(), [(0, 3), (3, 6), (6, 8)])

  def test_restart_budget(self):
    budget = RestartBudget(1)
    with self.assertLogs("absl", "WARNING"):
      budget.take("actor 0 died")
    with self.assertRaisesRegex(ActorFailure, "actor 0 died; 1 actor restart allowed per run"):
      budget.take("actor 0 died")

  def test_worker_guards(self):
    runtime = _Worker(ActorPlan((None, None), (1, 1), 8, 4, 2))
    with self.assertRaisesRegex(RuntimeError, "not started"):
      runtime.save()
    with self.assertRaisesRegex(RuntimeError, "call start"):
      runtime.restore([{}, {}])
    runtime.started = True
    with self.assertRaisesRegex(ValueError, "1 actor states for 2 actors"):
      runtime.restore([{}])
    runtime.restore([{"a": 1}, {"a": 2}])
    self.assertEqual(runtime.pushed, [{"a": 1}, {"a": 2}])
    self.assertEqual(runtime.save(), [{"a": 1}, {"a": 2}])

  def test_split(self):
    self.assertEqual(split(list(range(5)), 2), [[0, 1, 2], [3, 4]])
    self.assertEqual(split([7], 3), [[7], [], []])
    self.assertEqual(split(list(range(10)), 2), [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]])

  def test_place(self):
    items = []
    place(items, 0, "a")
    place(items, 1, "b")
    place(items, 0, "c")
    self.assertEqual(items, ["c", "b"])


class PatienceTest(absltest.TestCase):

  def test_measured_waits_a_multiple_of_the_longest_answer_never_below_the_floor(self):
    patience = Patience()
    self.assertEqual(patience.seconds("collect"), Patience.UNMEASURED_S)  # Nothing measured.
    patience.answered("collect", 0.5)
    self.assertEqual(patience.seconds("collect"), Patience.FLOOR_S)  # 10 x 0.5 s < 60 s.
    patience.answered("collect", 9.0)
    patience.answered("collect", 2.0)  # The longest so far counts.
    self.assertEqual(patience.seconds("collect"), 90.0)
    self.assertEqual(patience.seconds("evaluate"), Patience.UNMEASURED_S)  # Per command.

  def test_a_fixed_wait_applies_to_every_command_but_leaves_starting_time_to_import(self):
    patience = Patience(2.0)
    patience.answered("collect", 30.0)
    self.assertEqual(patience.seconds("collect"), 2.0)
    self.assertEqual(patience.seconds("evaluate"), 2.0)
    self.assertEqual(patience.seconds("start"), Patience.STARTUP_S)
    self.assertEqual(Patience(500.0).seconds("start"), 500.0)


if __name__ == "__main__":
  absltest.main()
