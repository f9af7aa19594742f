"""One save/restore protocol: every object a checkpoint holds is a Saveable, and no class of
rlff names its state any other way (torch's own objects keep torch's names)."""

import ast

from absl.testing import absltest

from rlff.agent import ppo
from rlff.envs import make_batch, make_environment
from rlff.saveable import Saveable
from tests.helpers import ROOT, tiny_config

OTHER_NAMES = ("get_state", "set_state", "state_dict", "load_state_dict", "get_actor_states",
               "set_actor_states")


class SaveableTest(absltest.TestCase):

  def test_no_class_of_rlff_defines_another_name_for_its_state(self):
    found = []
    for path in sorted((ROOT / "rlff").rglob("*.py")):
      for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ClassDef):
          found += [f"{path.relative_to(ROOT)}:{node.name}.{item.name}" for item in node.body
                    if isinstance(item, ast.FunctionDef) and item.name in OTHER_NAMES]
    self.assertEqual(found, [])

  def test_what_a_checkpoint_holds_is_saveable(self):
    from rlff.training import build
    from rlff.runtime import make_runtime
    config = tiny_config(method="rlff", task="walker-walk")
    obs_dim, act_dim = build.env_specs(config.task)
    agent = build.make_agent(config, obs_dim, act_dim)
    learner = build.make_learner(config, agent, obs_dim, act_dim, 6)
    plan = build.actor_plan(config, obs_dim, act_dim)
    objects = [make_environment("walker-walk", 0), make_batch("walker-walk", [0, 1]),
               make_environment("Hopper-v5", 0), plan.recipes[0](), learner,
               learner.relabeller, ppo.ReturnScaler(2, 0.99), make_runtime("inprocess", plan)]
    objects[-1].start(agent.policy_variables())
    for obj in objects:
      self.assertIsInstance(obj, Saveable, type(obj).__name__)
      obj.restore(obj.save())


if __name__ == "__main__":
  absltest.main()
