"""Every file operation of a run, its resume, a sweep, collect_demos, make_failures and plot,
failed with every error a machine gives, in turn; prints a table of what each did
(launch/faults/, BUILD_NOTES).

  python launch/inject_faults.py                 # every case, every point, every error
  python launch/inject_faults.py --cases=run,plot --errnos=ENOSPC,EIO

A row is a point (the operation and the line of rlff that made it), a column an error; a cell
is `ok` where the program ended with one line (or finished as if nothing failed), what was on
disk stayed whole and the same command afterwards wrote the uninterrupted run's metrics, and
names the check that failed otherwise. tests/test_fault_injection.py runs each point once.
"""

import _bootstrap  # puts the checkout on sys.path first

import errno
import json
import subprocess
import sys
import time

from absl import flags, logging

from faults import injector, programs, scripts
from rlff.training import cli
from tests.helpers import tiny_config

_CASES = flags.DEFINE_list("cases", ["run", "resume", *scripts.CASES],
                           f"Programs: run, resume, {', '.join(scripts.CASES)}.")
_ERRNOS = flags.DEFINE_list("errnos", [errno.errorcode[c] for c in injector.ERRNOS],
                            "Errors to inject, by name.")


def _cell(result: dict) -> str:
  if not result["fired"]:
    return "not reached"
  problems = [result["ended"]] if result["ended"].startswith("traceback") else []
  problems += [f"whole: {result['whole']}"] if result["whole"] != "ok" else []
  problems += [f"resume {result['resumed']}"] if result["resumed"] != "ok" else []
  return "; ".join(problems) or "ok"


def main(argv):
  del argv
  logging.set_verbosity(logging.ERROR)
  try:
    codes = [getattr(errno, name) for name in _ERRNOS.value]
  except AttributeError as e:
    cli.fail(f"--errnos: no such error {str(e).split()[-1]}")
  config = tiny_config(**{"ppo.num_envs": 2, "runtime.num_actors": 1, "steps": 256,
                          "eval.every_steps": 0, "eval.episodes": 1,
                          "checkpoint.every_steps": 128})
  cases = {"run": lambda: programs.RunCase(config),
           "resume": lambda: programs.RunCase(config, resumed=True, stop_step=128)}
  unknown = [name for name in _CASES.value if name not in cases and name not in scripts.CASES]
  if unknown:
    cli.fail(f"--cases: {unknown[0]!r} is not one of {', '.join([*cases, *scripts.CASES])}")
  start, failures, total = time.time(), 0, 0
  print("| case | operation | where | calls | " + " | ".join(_ERRNOS.value) + " |")
  print("|---|---|---|---|" + "---|" * len(codes))
  for name in _CASES.value:
    for operation, where, calls, results in _points(name, cases, codes):
      cells = [_cell(result) for result in results]
      failures += sum(cell != "ok" for cell in cells)
      total += len(cells)
      print(f"| {name} | {operation} | {where} | {calls} | " + " | ".join(cells) + " |",
            flush=True)
  print(f"\n{total} injections, {failures} not ok, {time.time() - start:.0f} s")


def _points(name, cases, codes):
  """(operation, where, calls, [result per code]) for each point of the case: a run's here, a
  script's from a process of its own (launch/faults/child.py)."""
  if name in cases:
    case = cases[name]()
    for (operation, where), calls in sorted(case.points().items()):
      yield operation, where, calls, [case.check((operation, where), calls, c) for c in codes]
    return
  child = subprocess.Popen([sys.executable, str(_bootstrap.ROOT / "launch/faults/child.py"), name,
                            ",".join(errno.errorcode[c] for c in codes)],
                           stdout=subprocess.PIPE, text=True)
  for line in child.stdout:
    point = json.loads(line)
    yield (point["operation"], point["where"], point["calls"],
           [point["cells"][errno.errorcode[c]] for c in codes])
  if child.wait():
    cli.fail(f"the {name} case stopped (exit {child.returncode}) before its points were done")


if __name__ == "__main__":
  cli.run(main)
