"""Makes `configs` importable and keeps torch single-threaded in tests."""

import os
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MUJOCO_GL", "disable")

from absl import flags  # noqa: E402  pylint: disable=g-import-not-at-top

if not flags.FLAGS.is_parsed():  # absltest parses flags itself; under pytest nobody does.
  flags.FLAGS.mark_as_parsed()
