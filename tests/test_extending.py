"""docs/extending.md's recipe for a method, followed literally: the doc's own snippet, executed
as written, declares a method in one place (one `registry.register` call, its reward function
beside it), which then gets its config fields, its validation, sweeps, metrics, figures and the
README's methods table with nothing else edited. Every python snippet of the doc runs."""

import re
import sys
import types
from unittest import mock

from absl.testing import absltest

from configs.base import get_base_config
from rlff.analysis import plotting
from rlff.errors import UserError
from rlff.methods import registry
from rlff.sweeps import sweep
from rlff.training import metrics, stored
from rlff.training.config import resolve
from rlff.training.train import train
from tests.helpers import ROOT, read_metrics, tiny_config

DOC = (ROOT / "docs" / "extending.md").read_text()


def snippets(section: str | None = None) -> list[str]:
  """The doc's ```python blocks, of one '## ' section or of the whole doc."""
  text = DOC
  if section is not None:
    start = DOC.index(f"## {section}\n")
    end = DOC.find("\n## ", start + 1)
    text = DOC[start:end if end > 0 else None]
  return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def the_doc_method() -> tuple[str, str]:
  """(its name, its field) as the doc's snippet declares them."""
  (code,) = snippets("A method")
  name = re.search(r'registry\.Method\(\s*"([^"]+)"', code).group(1)
  field = re.search(r'fields=\{"([^"]+)"', code).group(1)
  return name, field


NAME, FIELD = the_doc_method()


def run_snippet(test: absltest.TestCase, code: str) -> types.ModuleType:
  """The snippet executed as written, as a module of its own (so that a Part naming
  `__name__` finds its class), removed again after the test."""
  module = types.ModuleType(f"docs_extending_snippet_{abs(hash(code))}")
  sys.modules[module.__name__] = module
  test.addCleanup(sys.modules.pop, module.__name__, None)
  exec(compile(code, "docs/extending.md", "exec"), module.__dict__)  # noqa: S102  (the doc)
  return module


def patched_registry(test: absltest.TestCase) -> None:
  """The shipped registry, restored after the test, without any method of the doc's name a
  reader may have declared already: the recipe's one place is then the doc's snippet."""
  for patch in (mock.patch.dict(registry.METHODS), mock.patch.dict(registry.SHAPING)):
    patch.start()
    test.addCleanup(patch.stop)
  if NAME in registry.METHODS:
    for field in registry.METHODS.pop(NAME).fields:
      registry.SHAPING.pop(field, None)


class MethodRecipeTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    patched_registry(self)
    (code,) = snippets("A method")
    run_snippet(self, code)

  def test_its_config_fields_and_their_checks(self):
    default = registry.SHAPING[FIELD].default
    self.assertEqual(get_base_config().shaping[FIELD], default)
    self.assertEqual(resolve(tiny_config(method=NAME, **{f"shaping.{FIELD}": 2.0}))
                     .shaping[FIELD], 2.0)
    with self.assertRaisesRegex(UserError, rf"^shaping.{FIELD} must be >= 0, got -1.0$"):
      resolve(tiny_config(method=NAME, **{f"shaping.{FIELD}": -1.0}))
    # A run stored before the field existed reads as its default.
    self.assertEqual(stored.added_fields()[f"shaping.{FIELD}"], default)
    self.assertEqual(stored.with_added_fields({"shaping": {}})["shaping"][FIELD], default)

  def test_sweeps_take_it(self):
    runs = sweep.grid(self.create_tempdir().full_path, sweep.Scripts.in_checkout(ROOT),
                      ["cartpole-balance"], [NAME, "ppo"], [0, 1], [1])
    self.assertEqual([(r.variant, r.seed) for r in runs],
                     [(NAME, 0), (NAME, 1), ("ppo", 0), ("ppo", 1)])
    self.assertIn(("method", NAME), runs[0].settings)

  def test_it_trains_logs_its_term_and_makes_a_figure(self):
    (column,) = registry.METHODS[NAME].metrics
    self.assertIn(column, metrics.columns())
    run_dir = self.create_tempdir().full_path
    train(tiny_config(method=NAME, **{f"shaping.{FIELD}": 0.25}), run_dir, tensorboard=False)
    self.assertEqual({row[column] for row in read_metrics(run_dir)}, {"0.25"})
    grouped = plotting.group([plotting.load_curve(run_dir)], "method")
    (row,) = plotting.summary(grouped, reps=100)
    self.assertEqual(row["label"], f"{NAME} (dense)")
    out = self.create_tempdir().full_path
    self.assertNotEmpty(plotting.figure(grouped, f"{out}/{NAME}"))

  def test_the_readme_table_has_its_row(self):
    method = registry.METHODS[NAME]
    self.assertIn(f"| `{NAME}` | none | {method.equation} | {method.description} |",
                  registry.markdown_table())

  def test_a_name_and_a_field_are_declared_once(self):
    method = registry.METHODS[NAME]
    with self.assertRaisesRegex(ValueError, rf"already has \['{FIELD}'\]"):
      registry.register(registry.Method(f"{NAME}-2", method.reward, fields=method.fields))
    with self.assertRaisesRegex(ValueError, "already declared"):
      registry.register(method)


class DocTest(absltest.TestCase):

  def test_the_shipped_registry_is_whole_again_after_the_recipe(self):
    test = absltest.TestCase()
    patched_registry(test)
    run_snippet(test, snippets("A method")[0])
    test.doCleanups()
    self.assertNotIn(NAME, registry.METHODS)
    self.assertNotIn(FIELD, registry.SHAPING)
    with self.assertRaisesRegex(UserError, f"unknown method '{NAME}'"):
      resolve(tiny_config(method=NAME))

  def test_every_snippet_runs_as_written(self):
    self.assertNotEmpty(snippets())
    for code in snippets():
      test = absltest.TestCase()
      patched_registry(test)
      try:
        run_snippet(test, code)
      finally:
        test.doCleanups()

  def test_a_method_that_adds_a_loss_trains_and_logs_it(self):
    patched_registry(self)
    (code,) = snippets("A method that adds a loss")
    run_snippet(self, code)
    (name,) = [n for n, m in registry.METHODS.items() if m.adds_loss and n != "sil"]
    (column,) = registry.METHODS[name].metrics
    run_dir = self.create_tempdir().full_path
    train(tiny_config(method=name, **{"network.init_log_std": -2.0}), run_dir,
          tensorboard=False)
    losses = [float(row[column]) for row in read_metrics(run_dir)]
    self.assertGreater(losses[0], 0.0)  # log sigma starts below the floor: the loss works.
    self.assertLess(losses[-1], losses[0])

  def test_it_names_every_reward_input(self):
    section = DOC[DOC.index("## A method"):DOC.index("## A task")]
    missing = [name for name in registry.INPUTS if f"`{name}`" not in section]
    self.assertEqual(missing, [], "docs/extending.md's method recipe does not name these")


if __name__ == "__main__":
  absltest.main()
