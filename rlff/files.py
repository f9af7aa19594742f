"""Small-file writes that never leave a half-written file behind."""

import os
import pathlib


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
