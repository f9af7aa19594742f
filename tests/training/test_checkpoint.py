"""Checkpoints: round trip, how many are kept, corrupt and missing files."""

import pathlib

import numpy as np
import torch
from absl.testing import absltest

from rlff.training import checkpoint
from rlff.errors import UserError


class CheckpointTest(absltest.TestCase):

  def test_round_trip_and_keep(self):
    directory = self.create_tempdir().full_path
    state = {"a": np.arange(3, dtype=np.uint32), "b": [np.zeros(2), 1.5, "x"],
             "t": torch.ones(2)}
    for step in (1, 2, 3):
      checkpoint.save(directory, step, state, keep=2)
    self.assertEqual(sorted(p.name for p in pathlib.Path(directory).glob("ckpt-*")),
                     ["ckpt-0000000002.pt", "ckpt-0000000003.pt"])
    loaded = checkpoint.to_numpy(checkpoint.load(checkpoint.latest(directory)))
    np.testing.assert_array_equal(loaded["a"], [0, 1, 2])
    self.assertEqual(loaded["b"][1:], [1.5, "x"])

  def test_corrupt_checkpoint_is_a_user_error(self):
    path = pathlib.Path(self.create_tempdir().full_path) / "ckpt.pt"
    path.write_bytes(b"not a checkpoint")
    with self.assertRaisesRegex(UserError, "cannot read checkpoint"):
      checkpoint.load(path)

  def test_one_flipped_bit_fails_the_checksum(self):
    path = checkpoint.write(pathlib.Path(self.create_tempdir().full_path) / "c.pt",
                            {"w": np.arange(1000, dtype=np.float32)})
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01  # A bit no torch check would notice: inside the array.
    path.write_bytes(bytes(data))
    with self.assertRaisesRegex(UserError, "fails its checksum"):
      checkpoint.load(path)

  def test_a_checkpoint_from_before_checksums_still_loads(self):
    path = pathlib.Path(self.create_tempdir().full_path) / "old.pt"
    torch.save({"step": 3}, path)
    self.assertEqual(checkpoint.load(path), {"step": 3})

  def test_missing_latest(self):
    self.assertIsNone(checkpoint.latest(self.create_tempdir().full_path))


if __name__ == "__main__":
  absltest.main()
