"""launch/render.py: a headless video of a tiny run's policy."""

import os
import pathlib
import subprocess
import sys

import numpy as np
from absl.testing import absltest
from PIL import Image

from rlff.training.train import train
from tests.helpers import tiny_config

ROOT = pathlib.Path(__file__).resolve().parents[2]
RENDER = [sys.executable, str(ROOT / "launch" / "render.py")]


def render(*args):
  # EGL (Mesa's, on a CPU) unless the environment names another backend for this test.
  env = {**os.environ, "MUJOCO_GL": os.environ.get("RLFF_TEST_GL", "egl")}
  return subprocess.run([*RENDER, *args], capture_output=True, text=True, timeout=300, cwd=ROOT,
                        env=env)


class RenderTest(absltest.TestCase):

  def setUp(self):
    super().setUp()
    self.run_dir = self.create_tempdir().full_path
    train(tiny_config(steps=256), self.run_dir, tensorboard=False)

  def test_writes_a_gif_of_the_episode(self):
    out = pathlib.Path(self.create_tempdir().full_path) / "episode.gif"
    result = render(f"--run_dir={self.run_dir}", f"--out={out}", "--max_steps=12", "--width=64",
                    "--height=48")
    self.assertEqual(result.returncode, 0, result.stderr)
    self.assertIn(f"wrote {out}: 13 frames", result.stdout)
    with Image.open(out) as image:
      self.assertEqual((image.format, image.size, image.n_frames), ("GIF", (64, 48), 13))
      self.assertGreater(np.asarray(image.convert("L")).std(), 0.0)  # Not a blank frame.

  def test_a_gymnasium_task(self):
    run_dir = self.create_tempdir().full_path
    train(tiny_config(task="Hopper-v5", steps=256), run_dir, tensorboard=False)
    out = pathlib.Path(self.create_tempdir().full_path) / "hopper.gif"
    result = render(f"--run_dir={run_dir}", f"--out={out}", "--max_steps=6", "--width=64",
                    "--height=48")
    self.assertEqual(result.returncode, 0, result.stderr)
    with Image.open(out) as image:
      self.assertEqual((image.size, image.n_frames), ((64, 48), 7))
      self.assertGreater(np.asarray(image.convert("L")).std(), 0.0)

  def test_bad_output_is_one_line_and_nothing_is_replaced(self):
    directory = pathlib.Path(self.create_tempdir().full_path)
    result = render(f"--run_dir={self.run_dir}", f"--out={directory / 'v.txt'}")
    self.assertEqual(result.returncode, 2)
    self.assertEqual(result.stderr.strip().splitlines()[-1],
                     f"render.py: error: {directory / 'v.txt'}: the output must be a .gif or "
                     ".mp4 file")
    existing = directory / "v.gif"
    existing.write_bytes(b"keep")
    result = render(f"--run_dir={self.run_dir}", f"--out={existing}")
    self.assertEqual(result.returncode, 2)
    self.assertIn("exists; pass --force to replace it", result.stderr)
    self.assertEqual(existing.read_bytes(), b"keep")


if __name__ == "__main__":
  absltest.main()
