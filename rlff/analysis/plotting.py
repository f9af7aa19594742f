"""Learning curves and result tables from run directories, as the paper reports them.

Every method is judged by the dense evaluation return (`eval/episode_return`) over environment
steps, whatever reward it trained on. Runs are grouped by task and by a label: the method (with
"(dense)" for alpha = 1) for the paper's Fig. 1, or the sparsity alpha for its Fig. 2.

Curves: the mean over seeds as a line, +- standard error as a dark band, +- standard deviation as
a light band. Table: the final return's mean, standard deviation (ddof = 1) and standard error,
and the interquartile mean with a 95% percentile-bootstrap confidence interval computed by
`rliable` (Agarwal et al. 2021), the way its library computes it for one task.
"""

import csv
import dataclasses
import io
import json
import pathlib

import numpy as np
from absl import logging

from rlff.errors import UserError
from rlff.training import rundirs
from rlff.analysis.intervals import iqm_interval
from rlff.files import atomic_write
from rlff.methods import registry

METRIC = "eval/episode_return"
GROUPINGS = ("method", "alpha", "arm")  # arm: the run directory's name (a sweep's variant).


@dataclasses.dataclass
class RunCurve:
  run_dir: pathlib.Path
  task: str
  method: str
  alpha: int
  seed: int
  steps: np.ndarray    # [K] environment steps of the evaluations.
  returns: np.ndarray  # [K] dense evaluation returns.
  config: dict = dataclasses.field(default_factory=dict, repr=False)

  @property
  def finished(self) -> bool:
    """Whether the run evaluated at (or past) its configured length: a run still going, or
    stopped, would cut every curve of its group short and put an early return in the table."""
    return int(self.steps[-1]) >= int(self.config.get("steps", 0))

  def label(self, group_by: str) -> str:
    if group_by == "alpha":
      return f"alpha={self.alpha}"
    if group_by == "arm":
      return rundirs.arm_of(self.run_dir) or self.method
    # A method on the dense reward whatever alpha says: its alpha changes nothing.
    dense_anyway = self.method in registry.METHODS and registry.uses_dense_reward(self.method)
    return f"{self.method} (dense)" if self.alpha == 1 and not dense_anyway else self.method


def find_runs(roots) -> list[pathlib.Path]:
  """Run directories (config.json and metrics.csv) under each root, sorted."""
  found = set()
  for root in roots:
    root = pathlib.Path(root)
    if not root.is_dir():
      raise UserError(f"{root}: no such directory")
    for config in root.rglob("config.json"):
      if (config.parent / "metrics.csv").is_file():
        found.add(config.parent)
  return sorted(found)


def load_curve(run_dir, metric: str = METRIC) -> RunCurve | None:
  """The run's evaluations; None if it has none yet."""
  run_dir = pathlib.Path(run_dir)
  try:
    config = json.loads((run_dir / "config.json").read_text())
  except (OSError, json.JSONDecodeError) as e:
    raise UserError(f"{run_dir}/config.json: cannot read ({e})") from None
  steps, values = [], []
  with open(run_dir / "metrics.csv", newline="") as f:
    for row in csv.DictReader(f):
      if row.get(metric):
        steps.append(int(row["step"]))
        values.append(float(row[metric]))
  if not steps:
    return None
  judged_on = config.get("eval", {}).get("task") or config["task"]  # A twin's: its sparse task.
  return RunCurve(run_dir, judged_on, config["method"], int(config["alpha"]),
                  int(config["seed"]), np.array(steps), np.array(values), config)


# Fields that may differ between the seeds of one curve.
_PER_RUN = ("seed", "steps", "runtime", "eval", "checkpoint")


def _flat(config: dict, prefix="") -> dict:
  out = {}
  for key, value in config.items():
    if key in _PER_RUN and not prefix:
      continue
    if isinstance(value, dict):
      out.update(_flat(value, f"{prefix}{key}."))
    else:
      out[f"{prefix}{key}"] = json.dumps(value)
  return out


def mixed_settings(curves: list[RunCurve]) -> list[str]:
  """Config fields (other than seed, length and runtime) on which the runs of a group differ."""
  flats = [_flat(c.config) for c in curves]
  keys = sorted(set().union(*flats))
  return [k for k in keys if len({f.get(k) for f in flats}) > 1]


def group(curves: list[RunCurve], group_by: str) -> dict[str, dict[str, list[RunCurve]]]:
  """{task: {label: [curves sorted by seed]}}, tasks and labels in first-seen order."""
  if group_by not in GROUPINGS:
    raise UserError(f"group_by must be one of {', '.join(GROUPINGS)}, got {group_by!r}")
  out: dict[str, dict[str, list[RunCurve]]] = {}
  for curve in curves:
    out.setdefault(curve.task, {}).setdefault(curve.label(group_by), []).append(curve)
  for task, labels in out.items():
    for label, runs in labels.items():
      runs.sort(key=lambda c: c.seed)
      mixed = mixed_settings(runs)
      if mixed:
        logging.warning("%s / %s mixes runs whose configs differ in %s%s", task, label,
                        ", ".join(mixed[:5]),
                        f" and {len(mixed) - 5} more" if len(mixed) > 5 else "")
  return out


def aligned(curves: list[RunCurve]) -> tuple[np.ndarray, np.ndarray]:
  """(steps [K], returns [seeds, K]) on the first run's evaluation steps, up to the shortest
  run; runs evaluated at other steps are interpolated linearly."""
  end = min(c.steps[-1] for c in curves)
  steps = curves[0].steps[curves[0].steps <= end]
  return steps, np.stack([np.interp(steps, c.steps, c.returns) for c in curves])


def bands(returns: np.ndarray) -> dict[str, np.ndarray]:
  """Mean, standard deviation (ddof 1; 0 for one seed) and standard error over seeds (axis 0)."""
  n = returns.shape[0]
  std = returns.std(axis=0, ddof=1) if n > 1 else np.zeros(returns.shape[1:])
  return {"mean": returns.mean(axis=0), "std": std, "se": std / np.sqrt(n)}


TABLE_COLUMNS = ("task", "label", "seeds", "final_step", "evaluations", "mean", "std", "se",
                 "iqm", "iqm_low", "iqm_high", "last_mean", "last_std", "lowest", "finals")
FINAL_EVALUATIONS = 5  # The final return: the mean of a run's last this many evaluations.


def final_returns(returns: np.ndarray, evaluations: int = FINAL_EVALUATIONS) -> np.ndarray:
  """Each run's final return, [seeds]: the mean of its last `evaluations` evaluations (one
  evaluation swings too much within a run to stand for where it ended)."""
  return returns[:, -evaluations:].mean(axis=1)


def summary(grouped, reps: int = 50_000, evaluations: int = FINAL_EVALUATIONS) -> list[dict]:
  """One row per (task, label): each seed's final return (the mean of its last `evaluations`
  evaluations up to the group's last common evaluation step) summarized, and the last
  evaluation beside it."""
  rows = []
  for task, labels in grouped.items():
    for label, curves in labels.items():
      steps, returns = aligned(curves)
      finals = final_returns(returns, evaluations)
      stats, last = bands(finals[:, None]), bands(returns[:, -1:])
      iqm, low, high = iqm_interval(finals, reps=reps)
      rows.append({"task": task, "label": label, "seeds": len(curves), "final_step": int(steps[-1]),
                   "evaluations": min(evaluations, len(steps)),
                   "mean": float(stats["mean"][0]), "std": float(stats["std"][0]),
                   "se": float(stats["se"][0]), "iqm": iqm, "iqm_low": low, "iqm_high": high,
                   "last_mean": float(last["mean"][0]), "last_std": float(last["std"][0]),
                   "lowest": float(finals.min()),
                   "finals": " ".join(f"{c.seed}:{v:.1f}" for c, v in zip(curves, finals))})
  return rows


def write_csv(rows: list[dict], path) -> None:
  """Atomically: a table written before stays whole if this one cannot be."""
  text = io.StringIO(newline="")
  writer = csv.DictWriter(text, fieldnames=TABLE_COLUMNS)
  writer.writeheader()
  for row in rows:
    writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
  atomic_write(path, text.getvalue())


def markdown(rows: list[dict]) -> str:
  lines = ["| task | method | seeds | final return, mean ± std | ± s.e. | IQM [95% CI] "
           "| last evaluation, mean ± std | lowest seed |", "|---|---|---|---|---|---|---|---|"]
  for r in rows:
    lines.append(f"| {r['task']} | {r['label']} | {r['seeds']} | {r['mean']:.1f} ± {r['std']:.1f} "
                 f"| {r['se']:.1f} | {r['iqm']:.1f} [{r['iqm_low']:.1f}, {r['iqm_high']:.1f}] "
                 f"| {r['last_mean']:.1f} ± {r['last_std']:.1f} | {r['lowest']:.1f} |")
  evaluations = sorted({r["evaluations"] for r in rows})
  lines.append(f"\nFinal return: each seed's mean of its last {'/'.join(map(str, evaluations))} "
               "evaluations (deterministic dense-reward episodes); IQM over seeds with rliable's "
               "95% stratified-bootstrap interval.")
  return "\n".join(lines) + "\n"


def figure(grouped, path_stem, title: str = "", metric: str = METRIC) -> list[pathlib.Path]:
  """One panel per task; writes <stem>.png and <stem>.pdf and returns their paths. The y axis
  names the metric plotted, so a figure of another column (forward progress) is not read as
  the return."""
  import matplotlib
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt

  tasks = list(grouped)
  labels = list(dict.fromkeys(label for t in tasks for label in grouped[t]))
  # tab10 repeats after ten labels; a tuning grid has more, so tab20 then (ten pairs of shades).
  palette = plt.get_cmap("tab10" if len(labels) <= 10 else "tab20")
  colours = {label: palette(i % palette.N) for i, label in enumerate(labels)}
  fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 3.4), squeeze=False)
  for ax, task in zip(axes[0], tasks):
    for label, curves in grouped[task].items():
      steps, returns = aligned(curves)
      b = bands(returns)
      colour = colours[label]
      ax.fill_between(steps, b["mean"] - b["std"], b["mean"] + b["std"], color=colour, alpha=0.12,
                      linewidth=0)
      ax.fill_between(steps, b["mean"] - b["se"], b["mean"] + b["se"], color=colour, alpha=0.35,
                      linewidth=0)
      ax.plot(steps, b["mean"], color=colour, linewidth=1.6, label=label)
    ax.set_title(task)
    ax.set_xlabel("environment steps")
    ax.grid(alpha=0.3)
  axes[0][0].set_ylabel("dense evaluation return" if metric == METRIC else metric)
  handles = {}
  for ax in axes[0]:
    for handle, label in zip(*ax.get_legend_handles_labels()):
      handles.setdefault(label, handle)
  # As many legend columns as the panels' width holds (3 a panel), as many rows as needed.
  ncol = min(len(handles), 3 * len(tasks), 6)
  rows = -(-len(handles) // ncol)
  fig.set_figheight(3.4 + 0.22 * rows)
  fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=ncol,
             fontsize=8, frameon=False)
  if title:
    fig.suptitle(title, fontsize=10)
  fig.tight_layout(rect=(0, 0.02 + 0.07 * rows, 1, 1))
  stem = pathlib.Path(path_stem)
  stem.parent.mkdir(parents=True, exist_ok=True)
  paths = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
  # Drawn in memory and renamed into place, so a figure made before stays whole if this one
  # cannot be written; no creation date, so the same runs make the same bytes.
  for path, options in zip(paths, ({"dpi": 110}, {"metadata": {"CreationDate": None}})):
    image = io.BytesIO()
    fig.savefig(image, format=path.suffix[1:], bbox_inches="tight", **options)
    atomic_write(path, image.getvalue())
  plt.close(fig)
  return paths
