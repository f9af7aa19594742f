"""The one adapter to dm_control's and Gymnasium's private attributes: nothing else in rlff or
launch/ reads a private attribute of another object, and every accessor still finds what it
names in the installed releases (a release that renames one fails here, by name)."""

import ast

import numpy as np
from absl.testing import absltest

from rlff.envs import load, make_environment, private
from tests.helpers import ROOT

# A namedtuple's API begins with an underscore and is public, as is os._exit (a watchdog
# thread's way to end its process: rlff/runtime/ray_runtime.py).
ALLOWED = {"_replace", "_asdict", "_make", "_fields", "_exit"}


class PrivateTest(absltest.TestCase):

  def test_no_other_module_reads_a_private_attribute(self):
    found = []
    for folder in ("rlff", "launch"):
      for path in sorted((ROOT / folder).rglob("*.py")):
        relative = path.relative_to(ROOT).as_posix()
        if relative == "rlff/envs/private.py":
          continue
        for node in ast.walk(ast.parse(path.read_text())):
          if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
              and not node.attr.startswith("__") and node.attr not in ALLOWED

              and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))):
            found.append(f"{relative}:{node.lineno} {ast.unparse(node)}")
    self.assertEqual(found, [])

  def test_the_dm_control_accessors_reach_what_they_name(self):
    control = load("walker-walk", 0).environment  # dm_control's own Environment.
    control.reset()
    self.assertEqual(private.step_count(control), 0)
    private.set_step_count(control, 5)
    self.assertEqual(private.step_count(control), 5)
    self.assertFalse(private.reset_next_step(control))
    self.assertEqual(private.substeps(control), 10)  # walker: 0.025 s control, 0.0025 physics.
    self.assertEqual(private.step_limit(control), 1000)
    self.assertIsInstance(private.warning_counts(control.physics), np.ndarray)
    views = control.physics.named
    private.set_named(control.physics, views)
    self.assertIs(control.physics.named, views)
    from dm_control.suite import walker
    self.assertEqual(private.suite_constant(walker, "STAND_HEIGHT"), 1.2)
    self.assertEqual(private.task_setting(control.task, "move_speed"), 1.0)

  def test_the_gymnasium_accessors_reach_what_they_name(self):
    adapter = make_environment("Hopper-v5", 0).environment.environment
    adapter.reset()
    adapter.step(np.zeros(3, np.float32))
    self.assertEqual(private.elapsed_steps(adapter.time_limit), 1)
    self.assertEqual(private.max_episode_steps(adapter.time_limit), 1000)
    inner = adapter.env.unwrapped
    self.assertEqual(private.gym_setting(inner, "healthy_reward"), 1.0)
    self.assertIsNone(private.gym_setting(inner, "no_such_setting"))
    self.assertEqual(private.gym_observation(inner).shape, (11,))


if __name__ == "__main__":
  absltest.main()
