"""rliable's interval estimates, reproducible: the IQM of one task and the probability of
improvement of one arm over another (Agarwal et al. 2021), as RESULTS.md reports them."""

import warnings

import numpy as np
import scipy.stats
from absl import logging

_SIZE = 0.95  # rliable's default coverage, which every figure here reports.


def _estimate(scores: dict, func, reps: int, seed: int):
  """rliable's stratified percentile bootstrap at 95%, seeded. Its resampling draws from numpy's
  global generator whatever random_state says, so that generator is seeded here and restored
  after: the same call gives the same interval, and the caller's randomness is untouched."""
  from rliable import library as rly
  global_state, verbosity = np.random.get_state(), logging.get_verbosity()
  np.random.seed(seed)
  logging.set_verbosity(logging.WARNING)  # rliable logs a line per estimate at INFO.
  try:
    with warnings.catch_warnings():
      warnings.simplefilter("ignore", FutureWarning)  # arch's RandomState notice.
      point, interval = rly.get_interval_estimates(scores, func, reps=reps,
                                                   confidence_interval_size=_SIZE,
                                                   random_state=np.random.RandomState(seed))
  finally:
    np.random.set_state(global_state)
    logging.set_verbosity(verbosity)
  key = next(iter(scores))
  return float(point[key][0]), float(interval[key][0, 0]), float(interval[key][1, 0])


def _estimate_at_once(arrays: list[np.ndarray], stat, reps: int, seed: int):
  """rliable's estimate for arrays of one shape [runs, tasks], its replicates drawn at once.

  rliable calls the statistic once a replicate in Python: 50,000 replicates of one IQM take
  about ten seconds, and a table has dozens. Each replicate draws, array after array, a run
  index per (run, task) from the seeded global generator, so with equal shapes one draw of
  [reps, arrays, runs, tasks] is the same stream in the same order; `stat` maps resampled
  arrays [reps, runs, tasks] to [reps]. Percentiles as arch takes them. The results are
  rliable's (to the bit where seen; tests/analysis/test_intervals.py holds the two side by
  side)."""
  runs, tasks = arrays[0].shape
  global_state = np.random.get_state()
  np.random.seed(seed)
  try:
    index = np.random.randint(0, runs, size=(reps, len(arrays), runs, tasks))
  finally:
    np.random.set_state(global_state)
  columns = np.arange(tasks)
  replicates = stat(*(a[index[:, i], columns] for i, a in enumerate(arrays)))
  point = stat(*(a[None] for a in arrays))[0]
  tail = (1 - _SIZE) / 2
  low, high = np.percentile(replicates, [100 * tail, 100 * (1 - tail)])
  return float(point), float(low), float(high)


def _iqm(resampled: np.ndarray) -> np.ndarray:
  """rliable's aggregate IQM (a 25% trimmed mean over runs and tasks) of each replicate."""
  return scipy.stats.trim_mean(resampled.reshape(len(resampled), -1), 0.25, axis=1)


def _improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
  """Mann-Whitney's U / (runs_x * runs_y) for each replicate and task, averaged over tasks: the
  share of pairs with x above y, ties counting half, which is what scipy's U counts."""
  above = (x[:, :, None] > y[:, None]).sum(axis=(1, 2)) + 0.5 * (
      x[:, :, None] == y[:, None]).sum(axis=(1, 2))
  return (above / (x.shape[1] * y.shape[1])).mean(axis=1)


def iqm_interval(finals: np.ndarray, reps: int = 50_000,
                 seed: int = 0) -> tuple[float, float, float]:
  """(IQM, CI low, CI high) of one task's final returns [seeds]."""
  finals = np.asarray(finals, dtype=np.float64).reshape(-1, 1)
  return _estimate_at_once([finals], _iqm, reps, seed)


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = 2_000,
                               seed: int = 0) -> tuple[float, float, float]:
  """(P(X > Y), CI low, CI high): the chance that a run of X ends above a run of Y on the same
  task (Mann-Whitney's U over all pairs of seeds, ties counting half), averaged over tasks.

  x [seeds_x, tasks] and y [seeds_y, tasks] (a 1-D array is one task). Unlike a difference of
  means it does not let one seed that took off outvote the others, which is why the failures
  test states its goal in it.
  """
  from rliable import metrics
  x, y = (np.asarray(a, dtype=np.float64) for a in (x, y))
  x, y = (a.reshape(-1, 1) if a.ndim == 1 else a for a in (x, y))
  if x.shape[1] != y.shape[1]:
    raise ValueError(f"x has {x.shape[1]} tasks and y {y.shape[1]}")
  if x.shape == y.shape:
    return _estimate_at_once([x, y], _improvement, reps, seed)
  func = lambda a, b: np.array([metrics.probability_of_improvement(a, b)])
  return _estimate({"x,y": [x, y]}, func, reps, seed)


def gap_share(arm: np.ndarray, sparse: np.ndarray, dense: np.ndarray, reps: int = 2_000,
              seed: int = 0) -> tuple[float, float, float]:
  """(share, CI low, CI high) of the gap between sparse and dense PPO that an arm recovers on
  one setting: (IQM arm - IQM sparse) / (IQM dense - IQM sparse), each arm's seeds resampled on
  their own (rliable's stratified bootstrap). 0 is sparse PPO's level, 1 the dense ceiling.

  It is meant for settings where the gap is real (dense above sparse with the intervals apart,
  the pilot's rule); where it is not there is nothing to recover, and this says so."""
  from rliable import metrics
  arms = [np.asarray(a, dtype=np.float64).reshape(-1, 1) for a in (arm, sparse, dense)]
  iqm = metrics.aggregate_iqm
  if iqm(arms[2]) <= iqm(arms[1]):
    raise ValueError("dense PPO is not above sparse PPO here: there is no gap to recover")
  if len({a.shape for a in arms}) == 1:
    share = lambda a, s, d: (_iqm(a) - _iqm(s)) / (_iqm(d) - _iqm(s))
    return _estimate_at_once(arms, share, reps, seed)
  func = lambda a, s, d: np.array([(iqm(a) - iqm(s)) / (iqm(d) - iqm(s))])
  return _estimate({"arm,sparse,dense": arms}, func, reps, seed)
