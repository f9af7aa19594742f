"""One golden run, in a process of its own whose numerical code paths are pinned.

`python -m tests.training.golden_run NAME OUT.csv [LR_SCALE]` trains the golden config of
NAME (RUNS) and writes its metrics.csv without the timing columns. `run_pinned()` (the runs of
test_golden.py) starts it through `command()`, pinned, so its numbers do not depend on the
processor:

The last bits of a float result depend on which kernel a library picks for the processor it
finds: torch's products and vector math (MKL's BLAS and VML), ATen's vectorized kernels (tanh,
reductions), numpy's products (OpenBLAS) and numpy's own SIMD loops each pick per instruction
set, and a walker's contacts turn one differing bit into a different rollout within a few
hundred steps. Each is held to one path through the variable the library reads for it; one
thread each, since MKL's and OpenBLAS's results also depend on how a product is split.

MKL is held to its COMPATIBLE path, not AVX2: asked for AVX2, MKL's BLAS takes it on Intel and
AMD alike, but its VML (torch.exp, torch.log) takes AVX2 only on Intel and a generic path on
AMD, so no AVX2 setting gives one result on both vendors. COMPATIBLE is one path everywhere.
Found and checked by running the golden runs under qemu-user (Debian's `qemu-user`) emulating
an AMD EPYC-Rome and an Intel Haswell beside a native Intel Xeon with AVX512-FP16/AMX
(BUILD_NOTES, "The processor's code paths and the golden files"). After regenerating the
files, check them on the other vendor:

  python -m tests.training.golden_run --cpu=EPYC-Rome ppo rlff ...

(about 3 minutes a run under emulation; it prints where each run departs from its file, or
"holds"). MuJoCo has no such choice (its wheel is built for one instruction set), and glibc's
math functions pick their FMA variants on every AVX2 processor alike.
"""

import csv
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

from rlff.methods import registry
from tests.helpers import ROOT, read_metrics, tiny_config

# What each library reads at load time to choose its code path (all set before importing them).
PINNED = {
    "ATEN_CPU_CAPABILITY": "avx2",      # ATen's vectorized CPU kernels.
    "MKL_CBWR": "COMPATIBLE",           # MKL's one path on every x86-64 vendor (see above).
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


GOLDEN = pathlib.Path(__file__).resolve().parent / "golden"
# name -> config fields: every method of the registry at alpha 5, and every named variant (at
# alpha 5 unless it sets its own). A method that learns from finished episodes (a part, or the
# run's best episodes, or failures relative to the run), and each variant of one, runs on
# Hopper-v5, whose episodes end early, so that its file holds what its state does, not only the
# steps before the first episode ends.
EPISODIC_TASK = "Hopper-v5"


def _task(fields: dict) -> dict:
  method = registry.METHODS[fields["method"]]
  episodic = method.part or method.reference == "best" or fields.get("failures.relative")
  return {"task": EPISODIC_TASK} if episodic else {}


RUNS = {**{name: {"method": name, "alpha": 5, **_task({"method": name})}
           for name in registry.METHODS},
        **{name: {"alpha": 5, **_task(registry.variant_fields(name)),
                  **registry.variant_fields(name)} for name in registry.VARIANTS}}


def golden_config(fields):
  return tiny_config(**{"task": "walker-walk", "runtime.num_actors": 1, "ppo.num_envs": 2,
                        "ppo.unroll_length": 128, "steps": 2 * 128 * 8, "eval.every_steps": 0,
                        "eval.episodes": 1, "checkpoint.every_steps": 0, "seed": 7, **fields})


def run_pinned(name: str, out: str, learning_rate_scale: float = 1.0, environment=None,
               cpu=None) -> list:
  """The golden run of `name` in a pinned subprocess (on top of `environment`, under an
  emulated `cpu` if one is named); its rows."""
  argv, pinned = command(name, out, learning_rate_scale, environment, cpu)
  subprocess.run(argv, cwd=ROOT, env=pinned, check=True, capture_output=True)
  with open(out, newline="") as f:
    return list(csv.DictReader(f))


def read_golden(name: str) -> list:
  with open(GOLDEN / f"{name}.csv", newline="") as f:
    return list(csv.DictReader(f))


def first_difference(got: list, want: list) -> str | None:
  """Where `got` first departs from `want` (None if every golden column matches)."""
  if len(got) != len(want):
    return f"{len(got)} rows, the file has {len(want)}"
  for row, (a, b) in enumerate(zip(got, want)):
    for key in sorted(b):  # Columns may be added; the golden ones must match.
      if a.get(key) != b[key]:
        return f"row {row} column {key}: {b[key]} (file) vs {a.get(key)}"
  return None


def main(name: str, out: str, learning_rate_scale: float = 1.0) -> None:
  from rlff.training.train import train
  config = golden_config(RUNS[name])
  config.ppo.learning_rate *= learning_rate_scale
  with tempfile.TemporaryDirectory() as run_dir:
    train(config, run_dir, tensorboard=False)
    rows = read_metrics(run_dir)
  with open(out, "w", newline="") as f:
    writer = csv.DictWriter(f, list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)


def command(name: str, out: str, learning_rate_scale: float = 1.0, environment=None,
            cpu: str | None = None) -> tuple[list, dict]:
  """The argv and environment of the pinned golden run of `name` (on top of `environment`),
  under qemu-user emulating `cpu` if one is named. The emulated interpreter does not find its
  venv from its own path, so it gets sys.path whole."""
  argv = [sys.executable, "-m", "tests.training.golden_run", name, out,
          repr(learning_rate_scale)]
  environment = pinned_environment(environment)
  if cpu is not None:
    argv = ["qemu-x86_64", "-cpu", cpu, os.path.realpath(sys.executable), *argv[1:]]
    environment["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
  return argv, environment


def check_emulated(cpu: str, names: list) -> int:
  """Each named golden run under an emulated `cpu`, against its file; 1 if any departs."""
  if shutil.which("qemu-x86_64") is None:
    print("golden_run: --cpu needs qemu-x86_64 (Debian's qemu-user)", file=sys.stderr)
    return 2
  departed = False
  with tempfile.TemporaryDirectory() as tmp:
    for name in names:
      difference = first_difference(run_pinned(name, os.path.join(tmp, f"{name}.csv"), cpu=cpu),
                                    read_golden(name))
      print(f"{cpu} {name}: {difference or 'holds'}")
      departed |= difference is not None
  return int(departed)


if __name__ == "__main__":
  from absl import flags
  flags.FLAGS.mark_as_parsed()
  if sys.argv[1].startswith("--cpu="):
    sys.exit(check_emulated(sys.argv[1].split("=", 1)[1], sys.argv[2:]))
  main(sys.argv[1], sys.argv[2], float(sys.argv[3]) if len(sys.argv) > 3 else 1.0)
