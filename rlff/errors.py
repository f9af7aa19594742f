"""The one exception type users see as a one-line message.

Anything raised as `UserError` is bad input (a config value, a file, a flag); the launch scripts
print its message and exit non-zero instead of showing a traceback. Every other exception is a
bug in rlff and keeps its traceback.
"""


class UserError(Exception):
  """Bad input, reported to the user as one line."""
