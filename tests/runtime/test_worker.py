"""The worker's side: a shared block two processes see alike, and the command loop answering a
learner over a pipe (its failures sent back up the pipe, never raised in the worker)."""

import multiprocessing as mp

import numpy as np
from absl.testing import absltest

from rlff.envs import PhysicsError
from rlff.runtime import worker

SHAPES = {"variables": ((3,), np.float32)}


class FakeActor:
  """Answers evaluate with the parameters it was sent; save/restore keep one number."""

  def __init__(self, fail_on_evaluate=None):
    self.state, self.fail = 0, fail_on_evaluate

  def evaluate(self, variables, seeds):
    if self.fail:
      raise self.fail
    return [float(variables.sum()) + s for s in seeds]

  def save(self):
    return {"n": self.state}

  def restore(self, state):
    self.state = state["n"]


def start(actor, shared):
  parent, child = mp.Pipe()
  proc = mp.get_context("fork").Process(
      target=worker.serve, args=(child, lambda: actor, shared.shm.name, shared.shapes, (0, 1)))
  proc.start()
  return parent, proc


class WorkerTest(absltest.TestCase):

  def test_a_block_attached_by_name_is_the_same_memory(self):
    block = worker.SharedArrays(SHAPES)
    other = worker.SharedArrays(SHAPES, name=block.shm.name)
    block.arrays["variables"][:] = [1, 2, 3]
    np.testing.assert_array_equal(other.arrays["variables"], [1, 2, 3])
    other.close()
    block.close(unlink=True)

  def test_the_loop_answers_each_command_until_close(self):
    shared = worker.SharedArrays({**SHAPES, **_rollout_shapes()})
    shared.arrays["variables"][:] = [1, 1, 1]
    conn, proc = start(FakeActor(), shared)
    try:
      self.assertEqual(conn.recv(), ("ready", None))
      conn.send(("evaluate", [10, 20]))
      self.assertEqual(conn.recv(), ("ok", [13.0, 23.0]))
      conn.send(("restore", {"n": 5}))
      self.assertEqual(conn.recv(), ("ok", None))
      conn.send(("save", None))
      self.assertEqual(conn.recv(), ("ok", {"n": 5}))
      conn.send(("close", None))
      proc.join(30)
      self.assertEqual(proc.exitcode, 0)
    finally:
      shared.close(unlink=True)

  def test_a_diverged_physics_and_a_bug_go_back_up_the_pipe(self):
    for error, kind in ((PhysicsError("bad step"), "diverged"), (ValueError("bug"), "error")):
      shared = worker.SharedArrays({**SHAPES, **_rollout_shapes()})
      conn, proc = start(FakeActor(fail_on_evaluate=error), shared)
      try:
        conn.recv()
        conn.send(("evaluate", [0]))
        got, text = conn.recv()
        self.assertEqual(got, kind)
        self.assertIn("bad step" if kind == "diverged" else "ValueError: bug", text)
        proc.join(30)
      finally:
        shared.close(unlink=True)


def _rollout_shapes():
  from rlff.agent.rollout import field_shapes
  return field_shapes(1, 1, 1, 1)


if __name__ == "__main__":
  absltest.main()
