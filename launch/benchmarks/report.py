"""What every figure shares: one JSON object per line, the hypervisor's steal over a
measurement, and the key=value settings that --set and --train_against give."""

import ast
import json

from rlff.errors import UserError
from rlff.sweeps.sweep import parse_setting


def emit(**record) -> None:
  print(json.dumps(record), flush=True)


def cpu_times():
  """The machine's CPU time counters (Linux /proc/stat), or None where there are none."""
  try:
    with open("/proc/stat") as f:
      return [int(x) for x in f.readline().split()[1:]]
  except (OSError, ValueError):
    return None


def steal_since(before):
  """Share of CPU time the hypervisor gave to other guests since a cpu_times() reading (the
  8th counter): on a shared host, the figure that says a measurement was starved."""
  after = cpu_times()
  if before is None or after is None or len(before) < 8:
    return None
  total = sum(after) - sum(before)
  return round((after[7] - before[7]) / total, 4) if total > 0 else None


def settings(items: list[str]) -> dict:
  """key=value texts as a flat dict of Python values (numbers, booleans, tuples parsed)."""
  out = {}
  for item in items:
    key, text = parse_setting(item)
    if text.lower() in ("true", "false"):  # As run.py's --config.<field>=false reads it.
      out[key] = text.lower() == "true"
      continue
    try:
      out[key] = ast.literal_eval(text)
    except (ValueError, SyntaxError):
      out[key] = text
  return out


def apply(config, values: dict, flag: str) -> None:
  """Sets each key=value of `values` (given by `flag`) on the config: an existing field."""
  config.lock()  # A setting must name an existing field, not add one.
  for key, value in values.items():
    try:
      config.update_from_flattened_dict({key: value})
    except (KeyError, AttributeError):
      raise UserError(f"{flag}={key}=...: no such config field") from None
    except (TypeError, ValueError) as e:
      raise UserError(f"{flag}={key}={value!r}: {e}") from None
