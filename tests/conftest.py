"""Test-wide settings: no rendering backend unless a test asks for one, and absl flags usable
under pytest (absltest parses them itself; under pytest nobody does).

`configs` and `tests` import from the checkout because tests/ is a package: pytest puts its
parent, the checkout, on sys.path (rootdir-relative imports, no path shim)."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

from absl import flags  # noqa: E402  (after MUJOCO_GL, which MuJoCo reads when imported)

if not flags.FLAGS.is_parsed():
  flags.FLAGS.mark_as_parsed()
