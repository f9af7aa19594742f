"""16-bit codes for a set's observations, each column over its own range: a wide set (Humanoid-v5's
348 columns) ships in under half its float32 bytes without D being able to tell it from a policy.

Float16, the obvious way to halve a file, rounds each value relative to its magnitude, and a
column that is constant over the task (13 of Humanoid-v5's: the bodies' masses in `cinert`, e.g.
8.907462) comes back as another constant (8.90625). The policy's samples hold the true value;
normalized by their spread, which is zero there, the expert's is far off, and a discriminator
separates the two by that alone, on held-out rows as well, and GAIL trained on a float16 set
learns less than on its float32 original (tests/data/test_quantize.py holds a constant column
exact).

Here column j is stored as integer codes c with x = (c + base_j) · step_j, step_j being the
column's range over 65,534: the rounding is at most half a step, ≤ 1/131,068 of the column's
range whatever its offset. A constant column comes back exactly itself and a value of exactly 0
exactly 0 (the grid is aligned on 0: `base` is an integer); the same MLP cannot tell these codes
from the float32 original (50.0% held out).
"""

import numpy as np

CODES = 65_534  # Steps across a column's range; the rounding at the ends takes the last code.


def encode(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
  """[N, D] floats -> (codes [N, D] uint16, base [D] int64, step [D] float64)."""
  x = np.asarray(x, np.float64)
  low, high = x.min(axis=0), x.max(axis=0)
  varies = high > low
  # A constant column c: step c, base 1, every code 0 (and 0 stays 0 with step 0).
  step = np.where(varies, (high - low) / CODES, low)
  unit = np.where(varies, step, 1.0)
  base = np.where(varies, np.floor(low / unit), 1.0)
  codes = np.clip(np.where(varies, np.rint(x / unit) - base, 0.0), 0, CODES + 1)
  return codes.astype(np.uint16), base.astype(np.int64), step


def decode(codes: np.ndarray, base: np.ndarray, step: np.ndarray) -> np.ndarray:
  """The float32 values `encode` was given, each within half a step of its column."""
  return ((codes.astype(np.float64) + base) * step).astype(np.float32)
