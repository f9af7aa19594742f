"""docs/extending.md's recipe for a method, followed literally: a toy method declared in one
place (one `registry.register` call, its reward function beside it) gets its config fields, its
validation, sweeps, metrics, figures and the README's methods table with nothing else edited."""

from unittest import mock

import numpy as np
from absl.testing import absltest

from configs.base import get_base_config
from rlff.errors import UserError
from rlff.experiments import config as config_module
from rlff.experiments import metrics, plotting, sweep
from rlff.experiments.config import resolve
from rlff.experiments.train import train
from rlff.methods import registry
from tests.helpers import ROOT, read_metrics, tiny_config


def toy_reward(env_reward, *, toy_weight: float):
  """r'(s, a) = r + toy_weight: the recipe's method."""
  return (env_reward + toy_weight).astype(np.float32), {"reward/toy_bonus": toy_weight}


TOY = registry.Method("toy", toy_reward, metrics=("reward/toy_bonus",),
                      description="A method made up for the recipe's test.",
                      equation="r + w", fields={"toy_weight": (0.5, "toy: the constant w.")})


class MethodRecipeTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    # The recipe's one place; patched so that the shipped registry is whole again afterwards.
    for patch in (mock.patch.dict(registry.METHODS), mock.patch.dict(registry.SHAPING)):
      patch.start()
      self.addCleanup(patch.stop)
    registry.register(TOY)

  def test_its_config_fields_and_their_checks(self):
    self.assertEqual(get_base_config().shaping.toy_weight, 0.5)
    self.assertEqual(resolve(tiny_config(method="toy", **{"shaping.toy_weight": 2.0}))
                     .shaping.toy_weight, 2.0)
    with self.assertRaisesRegex(UserError, r"^shaping.toy_weight must be >= 0, got -1.0$"):
      resolve(tiny_config(method="toy", **{"shaping.toy_weight": -1.0}))
    # A run stored before the field existed reads as its default.
    self.assertEqual(config_module.added_fields()["shaping.toy_weight"], 0.5)
    self.assertEqual(config_module.with_added_fields({"shaping": {}})["shaping"]["toy_weight"],
                     0.5)

  def test_sweeps_take_it(self):
    runs = sweep.grid(self.create_tempdir().full_path, sweep.Scripts.in_checkout(ROOT),
                      ["cartpole-balance"], ["toy", "ppo"], [0, 1], [1])
    self.assertEqual([(r.variant, r.seed) for r in runs],
                     [("toy", 0), ("toy", 1), ("ppo", 0), ("ppo", 1)])
    self.assertIn(("method", "toy"), runs[0].settings)

  def test_it_trains_logs_its_term_and_makes_a_figure(self):
    self.assertIn("reward/toy_bonus", metrics.columns())
    run_dir = self.create_tempdir().full_path
    train(tiny_config(method="toy", **{"shaping.toy_weight": 0.25}), run_dir, tensorboard=False)
    self.assertEqual({row["reward/toy_bonus"] for row in read_metrics(run_dir)}, {"0.25"})
    curves = [plotting.load_curve(run_dir)]
    grouped = plotting.group(curves, "method")
    (row,) = plotting.summary(grouped, reps=100)
    self.assertEqual(row["label"], "toy (dense)")
    out = self.create_tempdir().full_path
    self.assertNotEmpty(plotting.figure(grouped, f"{out}/toy"))

  def test_the_readme_table_has_its_row(self):
    self.assertIn("| `toy` | none | r + w | A method made up for the recipe's test. |",
                  registry.markdown_table())

  def test_the_shipped_registry_is_whole_again_afterwards(self):
    self.doCleanups()
    self.assertNotIn("toy", registry.METHODS)
    self.assertNotIn("toy_weight", registry.SHAPING)
    with self.assertRaisesRegex(UserError, "unknown method 'toy'"):
      resolve(tiny_config(method="toy"))

  def test_a_field_is_declared_once(self):
    with self.assertRaisesRegex(ValueError, r"already has \['toy_weight'\]"):
      registry.register(registry.Method("toy-2", toy_reward, fields={"toy_weight": (1.0, "")}))
    with self.assertRaisesRegex(ValueError, "already declared"):
      registry.register(TOY)


if __name__ == "__main__":
  absltest.main()
