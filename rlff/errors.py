"""The one exception type users see as a one-line message, and the one line a fault of the
machine is reported as.

Anything raised as `UserError` is bad input (a config value, a file, a flag); an `OSError` from
a file operation (disk full, read-only, no permission, a name too long, an I/O error) is the
machine's, not rlff's. The launch scripts print either as one line and exit non-zero instead of
showing a traceback (`one_line`). Every other exception is a bug in rlff and keeps its
traceback.
"""

import errno


class UserError(Exception):
  """Bad input, reported to the user as one line."""


def one_line(error: BaseException) -> str | None:
  """The line the launch scripts print for `error`, or None for a bug (its traceback shows).
  A machine's fault names what failed (the error, its code) and where (the file)."""
  if isinstance(error, UserError):
    return str(error)
  if isinstance(error, OSError) and error.errno is not None:
    code = errno.errorcode.get(error.errno, str(error.errno))
    where = " -> ".join(str(f) for f in (error.filename, error.filename2) if f is not None)
    return f"{error.strerror or code} ({code}){f': {where}' if where else ''}"
  return None
