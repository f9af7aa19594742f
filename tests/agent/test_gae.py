"""GAE against a hand computation and against the discounted return at lambda = 1."""

import numpy as np
from absl.testing import absltest

from rlff.agent.gae import gae


class GaeTest(absltest.TestCase):

  def test_hand_computation_with_truncation_and_termination(self):
    g, lam = 0.9, 0.8
    # One env, 4 steps: episode A ends by time limit after step 1 (discount 1, bootstrap from its
    # final observation), episode B terminates after step 3 (discount 0), step 4 starts episode C
    # and the rollout ends mid-episode (bootstrap from V(s'_4)).
    r = np.array([[1.0], [2.0], [3.0], [4.0]])
    v = np.array([[0.5], [1.0], [1.5], [2.0]])
    next_v = np.array([[0.7], [1.5], [9.0], [2.5]])  # V(final obs A), V(s_3), V(final B), V(s'_4)
    discount = np.array([[1.0], [1.0], [0.0], [1.0]])
    last = np.array([[1.0], [0.0], [1.0], [0.0]])
    d1 = 1.0 + g * 0.7 - 0.5
    d2 = 2.0 + g * 1.5 - 1.0
    d3 = 3.0 + 0.0 - 1.5          # terminated: no bootstrap, V(final B)=9 must be ignored
    d4 = 4.0 + g * 2.5 - 2.0
    a4 = d4
    a3 = d3                       # does not see step 4 (next episode)
    a2 = d2 + g * lam * a3
    a1 = d1                       # truncated: does not see step 2
    adv, ret = gae(r, v, next_v, discount, last, g, lam)
    np.testing.assert_allclose(adv[:, 0], [a1, a2, a3, a4])
    np.testing.assert_allclose(ret, adv + v)

  def test_lambda_one_is_discounted_return_minus_value(self):
    rng = np.random.default_rng(0)
    r, v = rng.normal(size=(6, 2)), rng.normal(size=(6, 2))
    next_v = np.vstack([v[1:], rng.normal(size=(1, 2))])
    zeros = np.zeros((6, 2))
    adv, _ = gae(r, v, next_v, np.ones((6, 2)), zeros, 0.95, 1.0)
    for b in range(2):
      expected = [sum(0.95**(k - t) * r[k, b] for k in range(t, 6)) + 0.95**(6 - t) * next_v[-1, b]
                  - v[t, b] for t in range(6)]
      np.testing.assert_allclose(adv[:, b], expected)


if __name__ == "__main__":
  absltest.main()
