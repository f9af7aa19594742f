"""Atomic, resumable, checksummed checkpoints.

A checkpoint is one file, written to a temporary name and renamed into place, then named in
`checkpoints/latest` (also replaced atomically): an interruption at any moment leaves the
previous checkpoint intact and findable. The file is a header line — MAGIC and the SHA-256 of
what follows — then the torch file of the state: a flipped byte or a cut file fails the check on
load instead of being trained on. Files are read with `weights_only=True`, so numpy arrays
inside states are stored as tensors and converted back on load. (Checkpoints written before the
header existed are plain torch files, and still load.)

torch is imported where a state is written or read, not with the module: what only finds
checkpoints by name (a sweep's status, plot.py) starts without seconds of importing torch.
"""

import errno
import hashlib
import io
import os
import pathlib

import numpy as np

from rlff.errors import UserError
from rlff.files import atomic_write

LATEST = "latest"
MAGIC = b"rlff-checkpoint sha256 "


def _to_torch(tree):
  import torch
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
  import torch
  if isinstance(tree, torch.Tensor):
    return tree.numpy()
  if isinstance(tree, dict):
    return {k: to_numpy(v) for k, v in tree.items()}
  if isinstance(tree, list):
    return [to_numpy(v) for v in tree]
  return tree


def _write_bytes(path: pathlib.Path, data: bytes) -> None:
  with open(path, "wb") as f:
    f.write(data)
    f.flush()
    os.fsync(f.fileno())


def write(path, state: dict) -> pathlib.Path:
  """One atomic torch file (serialized in memory, written under a temporary name, fsync,
  rename). A failed write (disk full, file too large) removes its temporary file and is a
  UserError naming the cause; whatever was at `path` before is untouched."""
  import torch
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  buffer = io.BytesIO()
  torch.save(_to_torch(state), buffer)
  payload = buffer.getvalue()
  header = MAGIC + hashlib.sha256(payload).hexdigest().encode() + b"\n"
  tmp = path.with_name(path.name + ".tmp")
  try:
    _write_bytes(tmp, header + payload)
    os.replace(tmp, path)
  except OSError as e:
    tmp.unlink(missing_ok=True)
    code = errno.errorcode.get(e.errno, "") if e.errno else ""
    raise UserError(f"cannot write checkpoint {path}: {e.strerror or e}"
                    f"{f' ({code})' if code else ''}; the previous checkpoint is kept") from None
  return path


def save(directory, step: int, state: dict, keep: int = 2) -> pathlib.Path:
  directory = pathlib.Path(directory)
  path = write(directory / f"ckpt-{step:010d}.pt", state)
  try:
    atomic_write(directory / LATEST, path.name + "\n")
  except OSError as e:
    raise UserError(f"cannot write {directory / LATEST}: {e.strerror or e}; it still names "
                    "the previous checkpoint") from None
  for old in sorted(directory.glob("ckpt-*.pt"))[:-keep]:
    old.unlink()
  return path


def latest(directory) -> pathlib.Path | None:
  """The newest complete checkpoint named by `latest`, or None if there is none."""
  marker = pathlib.Path(directory) / LATEST
  if not marker.exists():
    return None
  path = marker.parent / marker.read_text().strip()
  return path if path.is_file() else None


def dangling(directory) -> bool:
  """Whether `latest` exists but names no checkpoint file (an interrupted copy, a hand edit)."""
  return (pathlib.Path(directory) / LATEST).exists() and latest(directory) is None


def newest_loadable(directory, before: pathlib.Path | None = None) -> pathlib.Path | None:
  """The newest ckpt-*.pt in `directory` (older than `before`, if given) that passes its
  checksum and loads, or None."""
  for path in sorted(pathlib.Path(directory).glob("ckpt-*.pt"), reverse=True):
    if before is not None and path.name >= before.name:
      continue
    try:
      load(path)
      return path
    except UserError:
      continue
  return None


def _payload(path, data: bytes) -> bytes:
  """The torch file inside a checkpoint's bytes, once its checksum holds."""
  if not data.startswith(MAGIC):
    return data  # Written before checksums: the torch file alone.
  header, newline, payload = data.partition(b"\n")
  want = header[len(MAGIC):].decode("ascii", "replace")
  if not newline or hashlib.sha256(payload).hexdigest() != want:
    raise UserError(f"checkpoint {path} fails its checksum (damaged or cut short)")
  return payload


def load(path) -> dict:
  try:
    data = pathlib.Path(path).read_bytes()
  except OSError as e:
    raise UserError(f"cannot read checkpoint {path}: {e.strerror or e}") from None
  payload = _payload(path, data)
  import torch
  try:
    return torch.load(io.BytesIO(payload), map_location="cpu", weights_only=True)
  except Exception as e:  # noqa: BLE001  (a damaged file may fail in any of torch's readers)
    what = f"{type(e).__name__}: {e}".splitlines()[0]
    raise UserError(f"cannot read checkpoint {path}: {what}") from None
