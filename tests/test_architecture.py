"""The package's shape, measured from its source: folders along the data flow, every import
pointing down it, no cycles, small modules and functions, and tests mirroring the modules.

  python -m pytest tests/test_architecture.py     # the check anyone can run
"""

import ast
import pathlib
import re
import subprocess
import sys

from absl.testing import absltest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "rlff"
# The rooms, bottom up: a module may import its own room and the rooms below it.
LAYERS = ("", "envs", "agent", "runtime", "data", "failures", "methods", "training", "sweeps",
          "analysis")
MAX_MODULE_LINES = 300
MAX_FUNCTION_LINES = 60
# Modules whose behaviour is tested through another module's tests.
NO_TEST_OF_THEIR_OWN = {
    "rlff/errors.py": "one exception type",
    "rlff/envs/wrapper.py": "forwards to the wrapped environment; tested through every wrapper",
}


def modules() -> list[pathlib.Path]:
  return sorted(PACKAGE.rglob("*.py"))


def module_name(path: pathlib.Path) -> str:
  parts = path.relative_to(ROOT).with_suffix("").parts
  return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def room(name: str) -> str:
  """'rlff.agent.ppo' -> 'agent'; 'rlff.errors' (and 'rlff') -> '' (the foundation)."""
  parts = name.split(".")
  return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS) else ""


def imports(path: pathlib.Path) -> set[str]:
  """Every module of rlff (and of launch/ or configs/) that `path` imports, at any depth."""
  found = set()
  package = module_name(path) if path.name == "__init__.py" else module_name(path).rsplit(".", 1)[0]
  for node in ast.walk(ast.parse(path.read_text())):
    if isinstance(node, ast.Import):
      found.update(alias.name for alias in node.names)
    elif isinstance(node, ast.ImportFrom):
      base = node.module or ""
      if node.level:
        base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1] + [base])
      for alias in node.names:  # `from rlff.agent import ppo` imports rlff.agent.ppo.
        candidate = f"{base}.{alias.name}"
        exists = (ROOT / (candidate.replace(".", "/") + ".py")).exists() or (
            ROOT / candidate.replace(".", "/")).is_dir()
        found.add(candidate if exists else base)
  return {name.strip(".") for name in found
          if name.split(".")[0] in ("rlff", "launch", "configs", "_bootstrap")}


def graph() -> dict[str, set[str]]:
  return {module_name(path): imports(path) for path in modules()}


class ArchitectureTest(absltest.TestCase):

  def test_every_module_is_in_a_room(self):
    for path in modules():
      parts = path.relative_to(PACKAGE).parts
      self.assertTrue(len(parts) == 1 or parts[0] in LAYERS, path)

  def test_imports_point_down_the_layout(self):
    for source, targets in graph().items():
      for target in targets:
        self.assertTrue(target.startswith("rlff"), f"{source} imports {target}: the package "
                        "never imports the launch scripts or the config files")
        self.assertLessEqual(LAYERS.index(room(target)), LAYERS.index(room(source)),
                             f"{source} imports {target}, a room above its own")

  def test_no_import_cycle(self):
    imported = graph()
    edges = {m: {t for t in targets if t in imported} for m, targets in imported.items()}
    state = {}

    def visit(node, path):
      state[node] = "open"
      for nxt in sorted(edges[node]):
        if nxt.startswith(node + "."):  # A package reaching into itself.
          continue
        if state.get(nxt) == "open":
          self.fail("import cycle: " + " -> ".join(path[path.index(nxt):] + [nxt]))
        if nxt not in state:
          visit(nxt, path + [nxt])
      state[node] = "done"

    for node in sorted(edges):
      if node not in state:
        visit(node, [node])

  def test_modules_and_functions_are_small(self):
    for path in modules():
      source = path.read_text()
      self.assertLessEqual(len(source.splitlines()), MAX_MODULE_LINES, path)
      for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
          length = node.end_lineno - node.lineno + 1
          self.assertLessEqual(length, MAX_FUNCTION_LINES, f"{path}:{node.lineno} {node.name}")

  def test_launch_scripts_and_their_modules_are_small_too(self):
    for path in sorted((ROOT / "launch").rglob("*.py")):
      self.assertLessEqual(len(path.read_text().splitlines()), MAX_MODULE_LINES, path)

  def test_tests_mirror_the_modules(self):
    for path in modules():
      relative = path.relative_to(ROOT).as_posix()
      if path.name == "__init__.py" or relative in NO_TEST_OF_THEIR_OWN:
        continue
      mirror = ROOT / "tests" / path.parent.relative_to(PACKAGE) / f"test_{path.name}"
      self.assertTrue(mirror.exists(), f"{relative} has no {mirror.relative_to(ROOT)}")

  def test_the_checker_sees_an_upward_import(self):
    self.assertEqual(room("rlff.methods.registry"), "methods")
    self.assertEqual(room("rlff.errors"), "")
    self.assertIn("rlff.agent.gae", imports(PACKAGE / "methods" / "rewards.py"))
    self.assertGreater(LAYERS.index(room("rlff.training.train")), LAYERS.index("agent"))


  def test_what_reads_only_files_and_the_registry_starts_without_torch(self):
    """A sweep's bookkeeping and plot.py's tables: torch costs seconds of every start."""
    modules = ["rlff.sweeps.sweep", "rlff.analysis.comparison", "configs.base"]
    code = (f"import sys; import {', '.join(modules)}; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'ray')))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=ROOT, timeout=120)
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertEqual(result.stdout.strip(), "[]")

  def test_the_readme_names_every_module(self):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Layout"):]
    section = section[:section.index("```", section.index("```") + 3)]
    named = set(re.findall(r"[A-Za-z_]+", section))
    scripts = sorted((ROOT / "launch").glob("*.py"))
    missing = [str(p.relative_to(ROOT)) for p in modules() + scripts
               if p.stem not in named and p.stem not in ("__init__", "_bootstrap")]
    self.assertEqual(missing, [], "README's Layout section does not name these")


if __name__ == "__main__":
  absltest.main()
