"""Learning curves and a results table from run directories (the paper's Fig. 1 and Fig. 2).

  python launch/plot.py --runs=runs/fig1 --out=results --name=fig1               # per method
  python launch/plot.py --runs=runs/fig1,runs/fig2 --methods=rlff --group_by=alpha \
      --out=results --name=fig2

Writes <out>/<name>.png, .pdf (one panel per task), .md and .csv (final return = each seed's
mean of its last --final_evaluations evaluations: mean, std, standard error, IQM with its 95%
bootstrap CI; the last evaluation beside it), and prints the table. With --compare, also
<name>_compare.md (P(X > Y) per task and over tasks, rliable's); with --gaps, <name>_gaps.md
(the share of the sparse-to-dense gap an arm recovers, per task); with --diagnostics,
<name>_diagnostics.md (each arm's late mean of the named metrics):

  python launch/plot.py --runs=runs/failures_test --group_by=arm --name=failures \
      --compare=rlff-plus:ppo,rlff-plus:rlff-plus-no-d \
      --diagnostics=disc/accuracy_policy,disc/log_d_p50,reward/advantage_bonus

--finals adds the per-seed final returns of tables written before (their .csv) to --compare, for
arms whose run directories are elsewhere; with no --runs, only the comparison is written:

  python launch/plot.py --finals=results/failures_test.csv,results/failures_test_hopper.csv \
      --name=failures_over_tasks --compare=rlff-plus:ppo
"""

import _bootstrap  # noqa: F401  (puts the checkout on sys.path first)

import os
import shlex
import sys

from absl import flags, logging

from rlff.training import cli
from rlff.analysis import comparison, plotting
from rlff.files import atomic_write, check_path

_RUNS = flags.DEFINE_list("runs", None, "Directories to search for run directories.")
_OUT = flags.DEFINE_string("out", "results", "Output directory.")
_NAME = flags.DEFINE_string("name", "curves", "File name stem of the outputs.")
_GROUP_BY = flags.DEFINE_enum("group_by", "method", list(plotting.GROUPINGS),
                              "One colour per method (Fig. 1) or per alpha (Fig. 2).")
_TASKS = flags.DEFINE_list("tasks", None, "Only these tasks, in this order (default: all found).")
_METHODS = flags.DEFINE_list("methods", None, "Only runs of these methods (e.g. rlff, for the "
                             "alpha figure).")
_SEEDS = flags.DEFINE_list("seeds", None, "Only runs of these seeds (default: all found).")
_ARMS = flags.DEFINE_list("arms", None, "Only runs of these arms: the run directory's name "
                             "without its alpha (a sweep's variant, e.g. rlff but not "
                             "rlff-shared, which --methods=rlff also keeps).")
_ALPHAS = flags.DEFINE_list("alphas", None, "Only runs of these sparsities (default: all found; "
                                "--group_by=arm keeps an arm's alphas together).")
_LABELS = flags.DEFINE_list("labels", None, "Only these labels, in this order, e.g. "
                            "'ppo (dense),ppo,gail,pofd,rlff' (default: all found).")
_METRIC = flags.DEFINE_string("metric", plotting.METRIC, "Column of metrics.csv to plot.")
_REPS = flags.DEFINE_integer("reps", 50_000, "Bootstrap resamples for the IQM interval.")
_TITLE = flags.DEFINE_string("title", "", "Figure title.")
_UNFINISHED = flags.DEFINE_bool("include_unfinished", False, "Also runs that have not reached "
                                 "their configured steps (left out by default, with a warning).")
_FINAL = flags.DEFINE_integer("final_evaluations", plotting.FINAL_EVALUATIONS,
                              "A run's final return is the mean of its last this many "
                              "evaluations.", lower_bound=1)
_COMPARE = flags.DEFINE_list("compare", None, "Pairs X:Y of labels: is X above Y (probability "
                             "of improvement per task and over tasks; its intervals take at "
                             "most 2,000 of --reps, each resample being a rank test).")
_FINALS = flags.DEFINE_list("finals", None, "Tables plot.py wrote (.csv): their per-seed final "
                            "returns join --compare beside those of --runs (filtered by "
                            "--tasks; --labels picks among the runs; a task and label in "
                            "both is refused).")
_GAPS = flags.DEFINE_list("gaps", None, "Triples [NAME=]ARM:SPARSE:DENSE of labels: the share "
                          "of the gap between sparse and dense PPO the arm recovers, per task; "
                          "triples with one NAME are averaged (<name>_gaps.md).")
_DIAGNOSTICS = flags.DEFINE_list("diagnostics", None, "Metrics of metrics.csv to tabulate per "
                                 "label: their mean over the last --diagnostics_fraction.")
_FRACTION = flags.DEFINE_float("diagnostics_fraction", 0.1, "The late part of a run the "
                               "diagnostics average over.", lower_bound=0.0, upper_bound=1.0)


def _filter(grouped, labels: bool = True):
  """--tasks (and --labels), in their order, on {task: {label: ...}}."""
  if _TASKS.value:
    grouped = {t: grouped[t] for t in _TASKS.value if t in grouped}
  if labels and _LABELS.value:
    grouped = {t: {k: g[k] for k in _LABELS.value if k in g} for t, g in grouped.items()}
  return {t: g for t, g in grouped.items() if g}


def _curves():
  """The runs under --runs that the filters keep, grouped by task and label."""
  curves = [c for c in map(lambda d: plotting.load_curve(d, _METRIC.value),
                           plotting.find_runs(_RUNS.value)) if c is not None]
  unfinished = [c for c in curves if not c.finished]
  if unfinished and not _UNFINISHED.value:
    logging.warning("left out %d unfinished run(s) (--include_unfinished keeps them): %s",
                    len(unfinished), ", ".join(str(c.run_dir) for c in unfinished[:5])
                    + (" ..." if len(unfinished) > 5 else ""))
    curves = [c for c in curves if c.finished]
  keep = ((_METHODS, lambda c: c.method), (_SEEDS, lambda c: str(c.seed)),
          (_ARMS, lambda c: c.label("arm")), (_ALPHAS, lambda c: str(c.alpha)))
  for flag, key in keep:
    if flag.value:
      curves = [c for c in curves if key(c) in flag.value]
  grouped = _filter(plotting.group(curves, _GROUP_BY.value))
  if not grouped:
    cli.fail(f"no evaluated runs under {', '.join(_RUNS.value)}")
  return grouped


def _write(path, table, command) -> str:
  atomic_write(path, f"{table}\nMade by `{command}`.\n")
  print(table)
  return path


def _curve_outputs(grouped, stem, command) -> list[str]:
  """The figure, and the table of final returns; their paths."""
  paths = [str(p) for p in plotting.figure(grouped, stem, _TITLE.value, _METRIC.value)]
  rows = plotting.summary(grouped, reps=_REPS.value, evaluations=_FINAL.value)
  plotting.write_csv(rows, f"{stem}.csv")
  return [*paths, _write(f"{stem}.md", plotting.markdown(rows), command), f"{stem}.csv"]


def _extra_tables(grouped, finals, pairs, triples, stem, command) -> list[str]:
  """The comparison, gap and diagnostics tables asked for; their paths."""
  written = []
  if pairs:
    rows = comparison.compare(finals, pairs, reps=min(_REPS.value, 2_000))
    written.append(_write(f"{stem}_compare.md", comparison.compare_markdown(rows), command))
  if triples:
    rows = comparison.gaps(finals, triples, reps=min(_REPS.value, 2_000))
    written.append(_write(f"{stem}_gaps.md", comparison.gaps_markdown(rows), command))
  if _DIAGNOSTICS.value and grouped:
    rows = comparison.diagnostics(grouped, _DIAGNOSTICS.value, _FRACTION.value)
    written.append(_write(f"{stem}_diagnostics.md", comparison.diagnostics_markdown(
        rows, _DIAGNOSTICS.value, _FRACTION.value), command))
  return written


def main(argv):
  if len(argv) > 1:
    cli.fail(f"unexpected arguments: {' '.join(argv[1:])}")
  if not _RUNS.value and not _FINALS.value:
    cli.fail("--runs is required: the directories holding the run directories")
  if not _RUNS.value and not _COMPARE.value and not _GAPS.value:
    cli.fail("--finals without --runs makes only a comparison: give --compare or --gaps")
  if os.path.exists(_OUT.value) and not os.path.isdir(_OUT.value):
    cli.fail(f"--out={_OUT.value} is a file, not a directory")
  check_path(f"{_OUT.value}/{_NAME.value}.png", "--out and --name")
  pairs = comparison.parse_pairs(_COMPARE.value or [])
  triples = comparison.parse_gaps(_GAPS.value or [])
  stored = _filter(comparison.read_finals(_FINALS.value or []), labels=False)
  grouped = _curves() if _RUNS.value else {}
  finals = comparison.merge_finals(comparison.finals_of(grouped, _FINAL.value), stored)
  stem = f"{_OUT.value}/{_NAME.value}"
  os.makedirs(_OUT.value, exist_ok=True)  # A comparison alone writes before any figure does.
  command = "python launch/plot.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
  paths = _curve_outputs(grouped, stem, command) if grouped else []
  paths += _extra_tables(grouped, finals, pairs, triples, stem, command)
  print("wrote " + ", ".join(paths))


if __name__ == "__main__":
  cli.run(main)
