"""Every file operation a program makes, made to fail in turn, as SQLite's test harness fails
every I/O operation in turn and checks that the database survives.

The points are found, not listed: `record` runs the program with the module-level file
functions wrapped (`open`, writes to the files rlff opens for writing, `os.fsync`,
`os.replace`, `os.rename`, `os.mkdir` (and so `os.makedirs`, `Path.mkdir`), `os.unlink`,
`os.remove`, `os.rmdir`) and names each call by the operation and the innermost line of rlff
or launch/ it came from. A point added to the code later is covered without anyone listing
it. `inject` runs the program again with one point failing once, midway through its calls,
with the error a machine really gives.
"""

import builtins
import contextlib
import errno
import io
import os
import pathlib
import traceback
from unittest import mock

ROOT = pathlib.Path(__file__).resolve().parents[2]
PROJECT = (str(ROOT / "rlff") + os.sep, str(ROOT / "launch") + os.sep)
HERE = str(pathlib.Path(__file__).resolve())
ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.ENAMETOOLONG, errno.EIO)
OS_FUNCTIONS = ("fsync", "replace", "rename", "mkdir", "unlink", "remove", "rmdir")
_REAL_OPEN = io.open


def site() -> str | None:
  """`path:line` of the innermost frame in rlff/ or launch/ (not this module), or None."""
  for frame in reversed(traceback.extract_stack()[:-2]):
    if frame.filename.startswith(PROJECT) and frame.filename != HERE:
      return f"{os.path.relpath(frame.filename, ROOT)}:{frame.lineno}"
  return None


class _Faults:
  """Counts calls per point, and fails the chosen one's `nth` call with `code`."""

  def __init__(self, target: tuple[str, str] | None = None, nth: int = 0, code: int = 0):
    self.counts: dict[tuple[str, str], int] = {}
    self.target, self.nth, self.code = target, nth, code
    self.fired = None  # The OSError raised, once it is.

  def hit(self, operation: str, path) -> None:
    where = site()
    if where is None:
      return
    point = (operation, where)
    self.counts[point] = self.counts.get(point, 0) + 1
    if self.fired is None and point == self.target and self.counts[point] == self.nth:
      self.fired = OSError(self.code, os.strerror(self.code), str(path))
      raise self.fired


class _Writing:
  """A file opened for writing, whose writes are points of their own (a full disk fails the
  write, not the open)."""

  def __init__(self, file, faults: _Faults, path):
    self._file, self._faults, self._path = file, faults, path

  def write(self, data):
    self._faults.hit("write", self._path)
    return self._file.write(data)

  def __getattr__(self, name):
    return getattr(self._file, name)

  def __iter__(self):
    return iter(self._file)

  def __enter__(self):
    return self

  def __exit__(self, *exc):
    self._file.close()


@contextlib.contextmanager
def _wrapped(faults: _Faults):
  def opener(file, mode="r", *args, **kwargs):
    faults.hit("open", file)
    handle = _REAL_OPEN(file, mode, *args, **kwargs)
    writing = any(c in mode for c in "wax+") and isinstance(file, (str, os.PathLike))
    return _Writing(handle, faults, file) if writing and site() is not None else handle

  def wrap(name, real):
    def call(*args, **kwargs):
      faults.hit(name, args[0] if args else "")
      return real(*args, **kwargs)
    return call

  patches = [mock.patch.object(builtins, "open", opener), mock.patch.object(io, "open", opener)]
  patches += [mock.patch.object(os, name, wrap(name, getattr(os, name))) for name in OS_FUNCTIONS]
  with contextlib.ExitStack() as stack:
    for patch in patches:
      stack.enter_context(patch)
    yield


def record(program) -> dict[tuple[str, str], int]:
  """Runs `program()` with every file operation counted: {(operation, site): calls}."""
  faults = _Faults()
  with _wrapped(faults):
    program()
  return faults.counts


def inject(program, point: tuple[str, str], calls: int, code: int):
  """Runs `program()` with `point` failing once, on its middle call of `calls`, with `code`;
  returns (the exception that ended it or None, whether the fault fired)."""
  faults = _Faults(point, max(1, (calls + 1) // 2), code)
  with _wrapped(faults):
    try:
      program()
    except BaseException as e:  # noqa: BLE001  (whatever ends it is the finding)
      return e, faults.fired is not None
  return None, faults.fired is not None
