"""One golden run, in a process of its own whose numerical code paths are pinned.

`python -m tests.experiments.golden_run NAME OUT.csv [LR_SCALE]` trains the golden config of
NAME (test_golden.RUNS) and writes its metrics.csv without the timing columns. test_golden.py
starts it with `pinned_environment()`, so its numbers do not depend on the processor:

The last bits of a float result depend on which kernel a library picks for the processor it
finds: torch's products (MKL), ATen's vectorized kernels (tanh, exp, reductions), numpy's
products (OpenBLAS) and numpy's own SIMD loops each pick per instruction set, and a walker's
contacts turn one differing bit into a different rollout within a few hundred steps. Each of
the four is held to its AVX2 path, which every x86-64 processor since 2013-2015 has, through the
variable the library reads for it; one thread each, since MKL's and OpenBLAS's results also
depend on how a product is split between threads. MuJoCo has no such choice (its wheel is built
for one instruction set), and glibc's math functions pick their FMA variants on every AVX2
processor alike.
"""

import csv
import os
import sys
import tempfile

# What each library reads at load time to choose its code path (all set before importing them).
PINNED = {
    "ATEN_CPU_CAPABILITY": "avx2",      # ATen's vectorized CPU kernels.
    "MKL_CBWR": "AVX2,STRICT",          # MKL's conditional numerical reproducibility.
    "OPENBLAS_CORETYPE": "Haswell",     # OpenBLAS's kernels (numpy's products).
    # numpy's own dispatched loops: never the AVX-512 ones where the processor has them.
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "ONEDNN_MAX_CPU_ISA": "AVX2",       # oneDNN (torch uses it for a few operators).
    "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
    "MUJOCO_GL": "disable",
}


def pinned_environment(base=None) -> dict:
  """`base` (default os.environ) with every variable of PINNED set to its pinned value."""
  return {**(os.environ if base is None else base), **PINNED}


def main(name: str, out: str, learning_rate_scale: float = 1.0) -> None:
  from rlff.experiments.train import train  # pylint: disable=g-import-not-at-top
  from tests.experiments.test_golden import RUNS, golden_config  # pylint: disable=g-import-not-at-top
  from tests.helpers import read_metrics  # pylint: disable=g-import-not-at-top
  config = golden_config(RUNS[name])
  config.ppo.learning_rate *= learning_rate_scale
  with tempfile.TemporaryDirectory() as run_dir:
    train(config, run_dir, tensorboard=False)
    rows = read_metrics(run_dir)
  with open(out, "w", newline="") as f:
    writer = csv.DictWriter(f, list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)


if __name__ == "__main__":
  from absl import flags  # pylint: disable=g-import-not-at-top
  flags.FLAGS.mark_as_parsed()
  main(sys.argv[1], sys.argv[2], float(sys.argv[3]) if len(sys.argv) > 3 else 1.0)
