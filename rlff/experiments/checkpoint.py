"""Atomic, resumable checkpoints.

A checkpoint is one torch file, written to a temporary name and renamed into place, then named
in `checkpoints/latest` (also replaced atomically): an interruption at any moment leaves the
previous checkpoint intact and findable. Files are read with `weights_only=True`, so numpy
arrays inside states are stored as tensors and converted back on load.
"""

import os
import pathlib

import numpy as np
import torch

from rlff.errors import UserError
from rlff.files import atomic_write

LATEST = "latest"


def _to_torch(tree):
  if isinstance(tree, np.ndarray):
    if tree.dtype == np.uint32:
      tree = tree.astype(np.int64)
    tree = np.ascontiguousarray(tree)
    return torch.from_numpy(tree if tree.flags.writeable else tree.copy())  # e.g. Ray's.
  if isinstance(tree, np.generic):
    return tree.item()
  if isinstance(tree, dict):
    return {k: _to_torch(v) for k, v in tree.items()}
  if isinstance(tree, (list, tuple)):
    return [_to_torch(v) for v in tree]
  return tree


def to_numpy(tree):
  """Tensors back to numpy arrays, recursively (for states that expect numpy)."""
  if isinstance(tree, torch.Tensor):
    return tree.numpy()
  if isinstance(tree, dict):
    return {k: to_numpy(v) for k, v in tree.items()}
  if isinstance(tree, list):
    return [to_numpy(v) for v in tree]
  return tree


def write(path, state: dict) -> pathlib.Path:
  """One atomic torch file (temporary name, fsync, rename)."""
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  tmp = path.with_name(path.name + ".tmp")
  with open(tmp, "wb") as f:
    torch.save(_to_torch(state), f)
    f.flush()
    os.fsync(f.fileno())
  os.replace(tmp, path)
  return path


def save(directory, step: int, state: dict, keep: int = 2) -> pathlib.Path:
  directory = pathlib.Path(directory)
  path = write(directory / f"ckpt-{step:010d}.pt", state)
  atomic_write(directory / LATEST, path.name + "\n")
  for old in sorted(directory.glob("ckpt-*.pt"))[:-keep]:
    old.unlink()
  return path


def latest(directory) -> pathlib.Path | None:
  """The newest complete checkpoint named by `latest`, or None if there is none."""
  marker = pathlib.Path(directory) / LATEST
  if not marker.exists():
    return None
  path = marker.parent / marker.read_text().strip()
  return path if path.exists() else None


def load(path) -> dict:
  try:
    return torch.load(path, map_location="cpu", weights_only=True)
  except Exception as e:  # pylint: disable=broad-except
    raise UserError(f"cannot read checkpoint {path}: {type(e).__name__}: {e}".splitlines()[0]) from None
