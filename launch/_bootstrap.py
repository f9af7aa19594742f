"""Puts the checkout's root on sys.path, so a launch script run as `python launch/x.py` from
any directory imports the config files' `configs.*` modules and the checkout's `rlff`.

The package never looks for launch/ or configs/: scripts pass their paths (`_bootstrap.ROOT`)."""

import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
  sys.path.insert(0, str(ROOT))
