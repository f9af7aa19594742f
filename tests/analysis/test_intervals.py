"""rlff.analysis.intervals: rliable's probability of improvement and the share of the gap an
arm recovers, on values known by hand, and the replicates drawn at once against rliable's own
loop (the IQM interval is also tested through plotting, tests/analysis/test_plotting.py)."""

import numpy as np
from absl.testing import absltest

from rliable import metrics

from rlff.analysis import intervals


class ProbabilityOfImprovementTest(absltest.TestCase):

  def test_known_values(self):
    # Pairs with x above y: 3>2, 5>2, 5>4, 6>2, 6>4 = 5 of 6.
    self.assertAlmostEqual(intervals.probability_of_improvement([3.0, 5.0, 6.0], [2.0, 4.0])[0],
                           5 / 6)
    # A tie counts half: (0.5 + 1) / 2.
    self.assertAlmostEqual(intervals.probability_of_improvement([2.0], [2.0, 1.0])[0], 0.75)
    self.assertEqual(intervals.probability_of_improvement([5.0, 6.0], [1.0, 2.0])[0], 1.0)
    # Two tasks: 1 on the first, 0 on the second; the mean over tasks.
    x, y = np.array([[5.0, 1.0], [6.0, 2.0]]), np.array([[1.0, 5.0], [2.0, 6.0]])
    self.assertEqual(intervals.probability_of_improvement(x, y)[0], 0.5)

  def test_interval_brackets_the_point_and_is_reproducible(self):
    x, y = [4.0, 1.0, 6.0, 7.0, 3.0], [2.0, 5.0, 1.0, 3.5, 0.5]
    state = np.random.get_state()[1].copy()
    point, low, high = intervals.probability_of_improvement(x, y, reps=500)
    self.assertAlmostEqual(point, 18.5 / 25)  # 4 + 1.5 (1 ties 1) + 5 + 5 + 3 pairs of 25.
    self.assertLess(low, point)
    self.assertGreater(high, point)
    self.assertBetween(low, 0.0, 1.0)
    self.assertEqual(intervals.probability_of_improvement(x, y, reps=500), (point, low, high))
    np.testing.assert_array_equal(np.random.get_state()[1], state)

  def test_tasks_must_match(self):
    with self.assertRaisesRegex(ValueError, "2 tasks and y 3"):
      intervals.probability_of_improvement(np.zeros((3, 2)), np.zeros((3, 3)))


class GapShareTest(absltest.TestCase):

  def test_known_values_and_an_interval_around_them(self):
    sparse, dense = [10.0, 10.0, 10.0, 10.0], [110.0, 110.0, 110.0, 110.0]
    self.assertAlmostEqual(intervals.gap_share([60.0] * 4, sparse, dense)[0], 0.5)
    self.assertAlmostEqual(intervals.gap_share([10.0] * 4, sparse, dense)[0], 0.0)
    self.assertAlmostEqual(intervals.gap_share([110.0] * 4, sparse, dense)[0], 1.0)
    self.assertAlmostEqual(intervals.gap_share([0.0] * 4, sparse, dense)[0], -0.1)
    arm = [40.0, 55.0, 60.0, 65.0, 80.0]  # IQM over 5 seeds: the middle three, 60.
    point, low, high = intervals.gap_share(arm, [8.0, 10.0, 12.0], [100.0, 110.0, 120.0],
                                           reps=500)
    self.assertAlmostEqual(point, 0.5)
    self.assertLess(low, point)
    self.assertGreater(high, point)
    self.assertEqual(intervals.gap_share(arm, [8.0, 10.0, 12.0], [100.0, 110.0, 120.0],
                                         reps=500), (point, low, high))

  def test_no_gap_is_said(self):
    with self.assertRaisesRegex(ValueError, "no gap to recover"):
      intervals.gap_share([5.0], [10.0, 12.0], [9.0, 11.0])


class AtOnceTest(absltest.TestCase):
  """Equal shapes take the replicates in one draw; the numbers must be rliable's (to the bit on
  the machines seen; held to 1e-12 so that another processor's summation order cannot fail it)."""

  def rliable(self, arrays, func, reps, seed):
    return intervals._estimate({"key": arrays}, lambda *a: np.array([func(*a)]), reps, seed)

  def test_iqm_poi_and_gap_share_equal_rliables_loop(self):
    iqm = metrics.aggregate_iqm
    rng = np.random.default_rng(7)
    for seed, (runs, tasks) in enumerate([(2, 1), (3, 1), (5, 2), (10, 3), (7, 1)]):
      x, y, dense = (np.round(rng.normal(10, 10, (runs, tasks)), seed % 2) for _ in range(3))
      dense = dense + 100
      with self.subTest(runs=runs, tasks=tasks):
        np.testing.assert_allclose(intervals.iqm_interval(x[:, 0], reps=300, seed=seed),
                                   self.rliable(x[:, :1], iqm, 300, seed), rtol=1e-12)
        np.testing.assert_allclose(
            intervals.probability_of_improvement(x, y, reps=300, seed=seed),
            self.rliable([x, y], metrics.probability_of_improvement, 300, seed), rtol=1e-12)
        share = lambda a, s, d: (iqm(a) - iqm(s)) / (iqm(d) - iqm(s))
        columns = [a[:, :1] for a in (x, y, dense)]
        np.testing.assert_allclose(intervals.gap_share(*columns, reps=300, seed=seed),
                                   self.rliable(columns, share, 300, seed), rtol=1e-12)


if __name__ == "__main__":
  absltest.main()
