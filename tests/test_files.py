"""rlff/files.py: atomic writes (also through checkpoints and demos) and the check that a path
is one the file system will take, refused in one line before any work."""

import os
import pathlib

from absl.testing import absltest

from rlff.errors import UserError
from rlff.files import atomic_write, check_path


class CheckPathTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    self.root = pathlib.Path(self.create_tempdir().full_path)

  def test_a_path_the_file_system_takes_passes(self):
    check_path(self.root / "runs" / "walker-walk" / "seed0", "--run_dir")
    check_path("runs/relative/name", "--run_dir")
    (self.root / "existing.npz").write_bytes(b"")
    check_path(self.root / "existing.npz", "--out")  # An existing file to replace is a path.

  def test_a_name_longer_than_the_file_system_takes(self):
    name_max = os.pathconf(self.root, "PC_NAME_MAX")
    with self.assertRaisesRegex(UserError, rf"^--run_dir: the name x{{32}}\.\.\. is "
                                rf"{name_max + 1} bytes, longer than the {name_max} this file "
                                r"system takes$"):
      check_path(self.root / ("x" * (name_max + 1)) / "seed0", "--run_dir")
    with self.assertRaises(OSError):  # What the check saves the run from.
      (self.root / ("x" * (name_max + 1))).mkdir()

  def test_a_path_longer_than_the_file_system_takes(self):
    parts = ["y" * 200] * 25  # 5,000 bytes of names, each one short enough.
    with self.assertRaisesRegex(UserError, r"^--root: the path is \d+ bytes, longer than the "
                                r"\d+ this file system takes$"):
      check_path(self.root.joinpath(*parts), "--root")

  def test_a_component_that_is_a_file(self):
    (self.root / "a-file").write_text("keep me")
    with self.assertRaisesRegex(UserError, r"^--out .*a-file/x.npz: .*a-file is a file, not a "
                                r"directory$"):
      check_path(self.root / "a-file" / "x.npz", "--out")
    self.assertEqual((self.root / "a-file").read_text(), "keep me")

  def test_a_nul_byte(self):
    with self.assertRaisesRegex(UserError, "^--run_dir: the path contains a NUL byte$"):
      check_path("runs/a\0b", "--run_dir")


class AtomicWriteTest(absltest.TestCase):

  def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(self):
    path = pathlib.Path(self.create_tempdir().full_path) / "latest"
    atomic_write(path, "old")
    with self.assertRaises(TypeError):
      atomic_write(path, 3)  # Neither text nor bytes: the write fails midway.
    self.assertEqual(path.read_text(), "old")
    self.assertEqual(sorted(p.name for p in path.parent.iterdir()), ["latest"])


if __name__ == "__main__":
  absltest.main()
