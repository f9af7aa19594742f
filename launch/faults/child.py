"""One script's fault cases in a process of its own (a script's absl flags are defined as it
loads, once a process): prints a JSON line a point, {"operation", "where", "calls", "cells":
{errno name: result}}.

  python launch/faults/child.py CASE ERRNO[,ERRNO...] [rotate]

`rotate` fails each point with one of the errors, in turn (the suite's way); without it, every
point with every one (launch/inject_faults.py's table).
"""

import errno
import json
import pathlib
import sys

LAUNCH = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(LAUNCH), str(LAUNCH.parent)]

from absl import logging  # noqa: E402  (after the paths it needs)

from faults import scripts  # noqa: E402


def main(case_name: str, names: str, mode: str = "") -> None:
  logging.set_verbosity(logging.ERROR)
  codes = [getattr(errno, name) for name in names.split(",")]
  case = scripts.CASES[case_name]()
  try:
    for i, ((operation, where), calls) in enumerate(sorted(case.points().items())):
      chosen = [codes[i % len(codes)]] if mode == "rotate" else codes
      cells = {errno.errorcode[c]: case.check((operation, where), calls, c) for c in chosen}
      print(json.dumps({"operation": operation, "where": where, "calls": calls,
                        "cells": cells}), flush=True)
  finally:
    case.close()


if __name__ == "__main__":
  main(*sys.argv[1:])
