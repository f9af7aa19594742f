"""metrics.csv (stable columns, one row per iteration) and TensorBoard events.

The CSV is cut back to the step the run starts from (the checkpoint's on resume, 0 for a run
that starts over after dying before its first checkpoint) and TensorBoard purges later events,
so an interrupted-and-resumed run has the same rows as an uninterrupted one.
"""

import csv
import math
import pathlib

from rlff.methods import discriminator, registry
from rlff.failures import own_episodes, relative



def metrics() -> tuple[str, ...]:
  """The columns every run has, whatever its method: one list, so runs compare column by column.
  Method terms (reward/*) come from the method registry, the discriminator's from its module."""
  return ("train/episode_return", "train/episode_return_sparse", "train/episode_forward",
          "train/episode_length",
          "train/episodes", "eval/episode_return", "eval/episode_return_std",
          "eval/episode_forward",
          "loss/policy", "loss/value", "loss/entropy",
          "ppo/approx_kl", "ppo/clip_fraction", "ppo/explained_variance", "ppo/learning_rate",
          *discriminator.METRICS, *own_episodes.METRICS, *relative.METRICS,
          "reward/env", *registry.metric_names(),
          "perf/sps", "perf/actor_sps", "perf/learner_seconds", "perf/eval_seconds",
          # The learner's iteration split: the method's relabelling (D's update, its part,
          # its auxiliary critic within it), PPO's epochs, the method's own loss after them.
          *LEARNER_SPLIT)


LEARNER_SPLIT = ("perf/relabel_seconds", "perf/disc_seconds", "perf/part_seconds",
                 "perf/aux_seconds", "perf/update_seconds", "perf/method_loss_seconds")


def columns() -> tuple[str, ...]:
  return ("step", "iteration", "wall_time") + metrics()


class MetricsLogger:

  def __init__(self, run_dir, start_step: int = 0, tensorboard: bool = True):
    run_dir = pathlib.Path(run_dir)
    self.columns, self.metrics = columns(), metrics()
    self.path = run_dir / "metrics.csv"
    if self.path.exists():
      with open(self.path, newline="") as f:
        kept = [row for row in csv.DictReader(f) if int(row["step"]) <= start_step]
      tmp = self.path.with_name("metrics.csv.tmp")
      with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, self.columns)
        writer.writeheader()
        writer.writerows(kept)
      tmp.replace(self.path)
    new = not self.path.exists()
    self._file = open(self.path, "a", newline="")
    self._writer = csv.DictWriter(self._file, self.columns, extrasaction="ignore")
    if new:
      self._writer.writeheader()
    self._tb = None
    if tensorboard:
      from torch.utils.tensorboard import SummaryWriter
      self._tb = SummaryWriter(str(run_dir), purge_step=start_step)

  def write(self, row: dict) -> None:
    unknown = set(row) - set(self.columns)
    if unknown:
      raise KeyError(f"metrics not in the stable column list: {sorted(unknown)}")
    self._writer.writerow({k: _fmt(v) for k, v in row.items()})
    self._file.flush()
    if self._tb is not None:
      for key in self.metrics:
        value = row.get(key)
        if value is not None and not (isinstance(value, float) and math.isnan(value)):
          self._tb.add_scalar(key, value, row["step"])

  def close(self) -> None:
    self._file.close()
    if self._tb is not None:
      self._tb.close()


def _fmt(value):
  return f"{value:.6g}" if isinstance(value, float) else value
