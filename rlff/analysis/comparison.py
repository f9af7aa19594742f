"""Whether one arm ends above another, and what each arm's terms did: the tables a comparison
stated before its runs is judged by (docs/results-archive.md, "What failures add").

`compare` answers "is X above Y" per task with the probability of improvement and its interval,
and over the tasks where both ran; `diagnostics` reads each arm's logged metrics (how well D
separates, what the shaping terms paid) so a return can be traced to the term that made it.
"""

import csv

import numpy as np

from rlff.errors import UserError
from rlff.analysis import intervals, plotting


def parse_pairs(texts) -> list[tuple[str, str]]:
  """"x:y" -> (x, y): the arm that should be above, and the one it is compared against."""
  pairs = []
  for text in texts:
    x, sep, y = text.partition(":")
    if not sep or not x or not y or ":" in y:
      raise UserError(f"--compare: {text!r} is not X:Y (e.g. rlff-plus:ppo)")
    pairs.append((x, y))
  return pairs


def finals_of(grouped, evaluations: int = plotting.FINAL_EVALUATIONS) -> dict:
  """{task: {label: each seed's final return}} from run directories' curves."""
  return {task: {label: plotting.final_returns(plotting.aligned(curves)[1], evaluations)
                 for label, curves in labels.items()}
          for task, labels in grouped.items()}


def read_finals(paths) -> dict:
  """{task: {label: each seed's final return}} from tables plot.py wrote (their `finals`
  column, "seed:value ..."): a comparison can then include arms whose run directories are not
  on this machine, and the over-tasks row can join tables made one task at a time."""
  finals = {}
  for path in paths:
    try:
      with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    except OSError as e:
      raise UserError(f"--finals: cannot read {path}: {e.strerror}") from None
    for row in rows:
      task, label, text = row.get("task"), row.get("label"), row.get("finals")
      if not task or not label or not text:
        raise UserError(f"--finals: {path} is not a table of plot.py (no task, label or "
                        "finals column)")
      try:
        values = np.array([float(pair.split(":")[1]) for pair in text.split()])
      except (IndexError, ValueError):
        raise UserError(f"--finals: {path}: {task} {label}'s finals {text!r} are not "
                        "seed:value pairs") from None
      if label in finals.setdefault(task, {}):
        raise UserError(f"--finals: {task} {label} appears twice (in {path})")
      finals[task][label] = values
  return finals


def merge_finals(*sources) -> dict:
  """One {task: {label: finals}} from several, refusing a (task, label) two of them hold: which
  would count is not for the code to guess."""
  merged = {}
  for source in sources:
    for task, labels in source.items():
      for label, values in labels.items():
        if label in merged.setdefault(task, {}):
          raise UserError(f"--finals: {task} {label} is both in the runs and in a table; "
                          "leave one out (--labels, --tasks)")
        merged[task][label] = values
  return merged


def compare(finals, pairs, reps: int = 2_000) -> list[dict]:
  """One row per (pair, task where both ran) and one over those tasks (when every task has the
  same number of seeds per arm, as rliable's matrix needs): P(X > Y) with its 95% interval,
  beside each arm's IQM with its own. `finals`: {task: {label: final returns}}."""
  rows = []
  for x, y in pairs:
    xs, ys = [], []
    for task, labels in finals.items():
      if x not in labels or y not in labels:
        continue
      fx, fy = labels[x], labels[y]
      xs.append(fx)
      ys.append(fy)
      rows.append({"x": x, "y": y, "task": task, "seeds": f"{len(fx)}/{len(fy)}",
                   "poi": intervals.probability_of_improvement(fx, fy, reps=reps),
                   "iqm_x": intervals.iqm_interval(fx, reps=reps),
                   "iqm_y": intervals.iqm_interval(fy, reps=reps)})
    if not xs:
      raise UserError(f"--compare: no task has runs of both {x} and {y} (the labels: "
                      f"{_labels(finals)})")
    if len(xs) > 1 and len({len(f) for f in xs}) == 1 and len({len(f) for f in ys}) == 1:
      rows.append({"x": x, "y": y, "task": f"over {len(xs)} tasks", "seeds": "",
                   "poi": intervals.probability_of_improvement(np.stack(xs, 1), np.stack(ys, 1),
                                                               reps=reps),
                   "iqm_x": None, "iqm_y": None})
  return rows


def _labels(finals) -> str:
  return ", ".join(sorted({label for labels in finals.values() for label in labels})) or "none"


def parse_gaps(texts) -> list[tuple[str, str, str, str]]:
  """"[NAME=]ARM:SPARSE:DENSE" -> (name, arm, sparse, dense). Triples sharing a NAME are one
  arm on several settings (its variant for each sparse form), averaged in one row; the name
  defaults to the arm's."""
  gaps = []
  for text in texts:
    name, sep, rest = text.rpartition("=")
    labels = rest.split(":")
    if (sep and not name) or len(labels) != 3 or not all(labels):
      raise UserError(f"--gaps: {text!r} is not [NAME=]ARM:SPARSE:DENSE "
                      "(e.g. rel=rel-end:ppo-end:ppo-dense)")
    gaps.append((name or labels[0], *labels))
  return gaps


def gaps(finals, triples, reps: int = 2_000) -> list[dict]:
  """One row per (triple, task where its three arms ran): the share of the sparse-to-dense gap
  the arm recovers, with its interval (intervals.gap_share); a task where dense PPO is not
  above sparse PPO has no gap to share, and its row says so. Then one row per NAME: the mean of
  its settings' shares (the number a choice among candidates is made by)."""
  rows, shares = [], {}
  for name, arm, sparse, dense in triples:
    for task, labels in finals.items():
      if not all(label in labels for label in (arm, sparse, dense)):
        continue
      row = {"name": name, "arm": arm, "sparse": sparse, "dense": dense, "task": task,
             "seeds": "/".join(str(len(labels[k])) for k in (arm, sparse, dense)), "share": None}
      try:
        row["share"] = intervals.gap_share(labels[arm], labels[sparse], labels[dense], reps=reps)
        shares.setdefault(name, []).append(row["share"][0])
      except ValueError:
        pass  # No gap: the row stays, with its cell empty.
      rows.append(row)
    if not any(row["arm"] == arm for row in rows):
      raise UserError(f"--gaps: no task has runs of all of {arm}, {sparse} and {dense} "
                      f"(the labels: {_labels(finals)})")
  for name, values in shares.items():
    rows.append({"name": name, "arm": name, "sparse": "", "dense": "", "seeds": "",
                 "task": f"mean over {len(values)} settings", "share": None,
                 "mean": float(np.mean(values))})
  return rows


def gaps_markdown(rows: list[dict]) -> str:
  lines = ["| arm | sparse | dense | task | seeds | share of the gap [95% CI] |",
           "|---|---|---|---|---|---|"]
  for r in rows:
    cell = (_triple(r["share"], 2) if r["share"] is not None
            else f"{r['mean']:.2f}" if "mean" in r else "no gap: dense is not above sparse")
    lines.append(f"| {r['arm']} | {r['sparse']} | {r['dense']} | {r['task']} | {r['seeds']} "
                 f"| {cell} |")
  lines.append("\nShare of the gap: (IQM arm − IQM sparse) / (IQM dense − IQM sparse) over seeds' "
               "final returns, with its 95% stratified-bootstrap interval; 0 is sparse PPO's "
               "level, 1 dense PPO's.")
  return "\n".join(lines) + "\n"


def _triple(triple, digits: int) -> str:
  """"point [low, high]", or nothing for a cell the row does not have."""
  if triple is None:
    return ""
  point, low, high = (f"{v:.{digits}f}" for v in triple)
  return f"{point} [{low}, {high}]"


def compare_markdown(rows: list[dict]) -> str:
  lines = ["| X | Y | task | seeds X/Y | P(X > Y) [95% CI] | IQM X | IQM Y |",
           "|---|---|---|---|---|---|---|"]
  for r in rows:
    lines.append(f"| {r['x']} | {r['y']} | {r['task']} | {r['seeds']} | {_triple(r['poi'], 2)} "
                 f"| {_triple(r['iqm_x'], 1)} | {_triple(r['iqm_y'], 1)} |")
  lines.append("\nP(X > Y): rliable's probability of improvement (Mann-Whitney U over pairs of "
               "seeds' final returns) with its 95% stratified-bootstrap interval; over tasks, the "
               "mean of the per-task probabilities.")
  return "\n".join(lines) + "\n"


def _late_means(run_dir, metrics, fraction: float) -> dict[str, float]:
  """Each metric's mean over the last `fraction` of the run's logged values (nan if never
  logged): where training ended, not its start. The file is read once for all of them."""
  values = {m: [] for m in metrics}
  with open(run_dir / "metrics.csv", newline="") as f:
    for row in csv.DictReader(f):
      for m in metrics:
        if row.get(m):
          values[m].append(float(row[m]))
  return {m: float(np.mean(v[-max(1, int(round(len(v) * fraction))):])) if v else float("nan")
          for m, v in values.items()}


def diagnostics(grouped, metrics, fraction: float = 0.1) -> list[dict]:
  """One row per (task, label): each metric's late mean, averaged over the seeds."""
  rows = []
  for task, labels in grouped.items():
    for label, curves in labels.items():
      runs = [_late_means(c.run_dir, metrics, fraction) for c in curves]
      values = {m: np.array([run[m] for run in runs]) for m in metrics}
      rows.append({"task": task, "label": label, "seeds": len(curves),
                   **{m: float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
                      for m, v in values.items()}})
  return rows


def diagnostics_markdown(rows: list[dict], metrics, fraction: float) -> str:
  lines = ["| task | arm | seeds | " + " | ".join(metrics) + " |",
           "|---|---|---|" + "---|" * len(metrics)]
  for r in rows:
    cells = ["—" if np.isnan(r[m]) else f"{r[m]:.3g}" for m in metrics]
    lines.append(f"| {r['task']} | {r['label']} | {r['seeds']} | " + " | ".join(cells) + " |")
  lines.append(f"\nEach metric: its mean over the last {fraction:.0%} of a run's logged values, "
               "averaged over seeds (— : never logged by that arm).")
  return "\n".join(lines) + "\n"
