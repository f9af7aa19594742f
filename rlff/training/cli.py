"""What every launch script shares: absl flag parsing and error reporting as one line.

`run(main)` parses flags (config files included) and calls `main`; a UserError, or any flag or
config error, prints `<program>: error: <message>` and exits with status 2, without a traceback.
"""

import os
import sys

from absl import app, flags

from rlff.errors import UserError, one_line


def _program() -> str:
  return os.path.basename(sys.argv[0])


def fail(message: str, status: int = 2):
  print(f"{_program()}: error: {message}", file=sys.stderr)
  sys.exit(status)


def _first_line(error: BaseException) -> str:
  cause = error
  while cause.__cause__ is not None or cause.__context__ is not None:  # The root cause's text.
    if isinstance(cause, UserError):
      break
    cause = cause.__cause__ or cause.__context__
  text = str(cause) if isinstance(cause, UserError) else str(error)
  lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
  if "Traceback (most recent call last):" in lines:  # A config file raised as it loaded: its
    return f"{lines[0]} {lines[-1]}"                   # error is the traceback's last line.
  return lines[0] if lines else type(error).__name__


def define_config(name: str, default: str, help_text: str):
  """DEFINE_config_file, whose `--config.<field>` overrides are checked as it is defined."""
  from ml_collections import config_flags
  try:
    holder = config_flags.DEFINE_config_file(name, default, help_text)
    # Listed with the launch script's own flags in --help, not under this module.
    flags.FLAGS.register_flag_by_module(sys.argv[0], flags.FLAGS[name])
    return holder
  except (KeyError, AttributeError) as e:
    _no_such_field(e)
  except Exception as e:  # noqa: BLE001  (ml_collections raises many kinds for a bad value)
    fail(f"bad --{name} override: {_first_line(e)}")


def _no_such_field(error: BaseException):
  field = _first_line(error).strip("\"'")
  overrides = [a for a in sys.argv[1:] if a.startswith("--") and "." in a.split("=")[0]]
  fail(f"no config field {field!r} (in {' '.join(overrides)})")


def config_value(holder):
  """The parsed config; a config file that failed to load is reported as one line."""
  try:
    value = holder.value
    value.keys()  # A config file that failed to load raises on first access.
    return value
  except UserError:
    raise
  except Exception as e:  # noqa: BLE001  (a config file may raise anything as it loads)
    lines = [line.strip() for line in str(e).splitlines() if line.strip()]
    fail(f"cannot load --{holder.name}: {lines[-1] if lines else type(e).__name__}")


def output_path(path: str, force: bool, suffixes=(".npz",)):
  """An output file the command may write: never silently replaces what is on disk."""
  import pathlib

  from rlff.files import check_path
  try:
    check_path(path, "--out")
  except UserError as e:
    fail(str(e))
  out = pathlib.Path(path)
  if out.exists() and not force:
    fail(f"{out} exists; pass --force to replace it")
  if out.suffix.lower() not in suffixes:
    fail(f"{out}: the output must be a {' or '.join(suffixes)} file")
  return out


def parse_flags(argv):
  try:
    return flags.FLAGS(argv)
  except (flags.Error, UserError) as e:
    fail(_first_line(e))
  except (KeyError, AttributeError) as e:  # An override inside a group: --config.ppo.nosuch=1.
    _no_such_field(e)


def guarded(main):
  """`main` with bad input and the machine's faults ended as one line (exit 2); a bug keeps its
  traceback. Apart from app.run so that a harness can call a script's main more than once."""
  def call(argv):
    try:
      return main(argv)
    except (UserError, OSError) as e:
      line = one_line(e)
      if line is None:  # An OSError that is no file operation's: a bug, with its traceback.
        raise
      fail(line)
  return call


def run(main):
  app.run(guarded(main), flags_parser=parse_flags)
