"""Small-file writes that never leave a half-written file behind, and the check that a path
is one the file system will take before anything is written to it."""

import os
import pathlib

from rlff.errors import UserError


def check_path(path, what: str) -> None:
  """A one-line UserError, before any work, for a path the file system would refuse: a NUL
  byte (the one byte besides '/' that Linux rejects in a name), a name or a whole path longer
  than the file system holds, or a component that is a file. `what` names the flag."""
  text = str(path)
  if "\0" in text:
    raise UserError(f"{what}: the path contains a NUL byte")
  absolute = pathlib.Path(os.path.abspath(text))
  existing = next(p for p in (absolute, *absolute.parents) if os.path.lexists(p))
  if not existing.is_dir():
    if existing != absolute:
      raise UserError(f"{what} {text}: {existing} is a file, not a directory")
    existing = existing.parent
  name_max = _pathconf(existing, "PC_NAME_MAX", 255)
  for name in absolute.relative_to(existing).parts:
    size = len(os.fsencode(name))
    if size > name_max:
      raise UserError(f"{what}: the name {name[:32]}... is {size} bytes, longer than the "
                      f"{name_max} this file system takes")
  path_max = _pathconf(existing, "PC_PATH_MAX", 4096)
  if len(os.fsencode(str(absolute))) >= path_max:
    raise UserError(f"{what}: the path is {len(os.fsencode(str(absolute)))} bytes, longer than "
                    f"the {path_max - 1} this file system takes")


def _pathconf(path, name: str, default: int) -> int:
  try:
    return os.pathconf(path, name)
  except (OSError, ValueError):
    return default


def atomic_write(path, data: str | bytes) -> None:
  """Writes a small file under a temporary name, then renames it into place: readers see the
  old file or the new one, never half of one."""
  path = pathlib.Path(path)
  tmp = path.with_name(path.name + ".tmp")
  try:
    if isinstance(data, str):
      tmp.write_text(data)
    else:
      tmp.write_bytes(data)
    os.replace(tmp, path)
  except OSError:
    tmp.unlink(missing_ok=True)  # The old file stays; the caller reports the error.
    raise
