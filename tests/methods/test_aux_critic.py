"""The auxiliary critic removes rlff's advantage bias: on a stationary toy problem the advantage
over V_aux has mean ~0 at every position of the unroll, while the advantage over the shared
critic (trained on the full shaped reward) is biased low, and by an amount that depends on the
step's position in the unroll."""

import math

import numpy as np
import torch
from absl.testing import absltest

from rlff.agent.gae import gae
from rlff.methods import rewards
from rlff.methods.aux_critic import AuxCritic

T, B, G, LAM, LAMBDA1 = 64, 16, 0.9, 0.95, 0.1


def critic(seed, normalize_targets=False):
  torch.manual_seed(seed)
  return AuxCritic(3, (16,), "tanh", 1e-2, epochs=4, num_minibatches=4, max_grad_norm=10.0,
                   seed=seed, normalize_targets=normalize_targets)


def base_reward(env_reward, log_d):
  return rewards.rlff_base_reward(env_reward, log_d, None, None, None, G, 1.0, lambda1=LAMBDA1,
                                  use_discriminator=True, failure_term="additive")


def advantages(kind: str, iterations: int = 60):
  """Trains rlff's critics on a one-state problem with i.i.d. rewards and a constant D; returns
  the advantage the sigmoid term reads, [T, B], at the end."""
  rng = np.random.default_rng(0)
  obs = torch.zeros(T * B, 3)
  main, aux = critic(1), critic(2)
  ones, zeros = np.ones((T, B)), np.zeros((T, B))
  log_d = np.full((T, B), math.log(0.5))
  for _ in range(iterations):
    env_reward = rng.uniform(size=(T, B))
    v = main.values(obs).reshape(T, B)
    v_aux = aux.values(obs).reshape(T, B)
    shaped, _ = rewards.rlff_reward(env_reward, log_d, None, None, v, v, v_aux, v_aux, ones,
                                    zeros, G, LAM, 1.0, lambda1=LAMBDA1, use_discriminator=True,
                                    use_advantage=True, advantage=kind, normalize_advantage=False,
                                    advantage_form="sigmoid", beta=1.0, failure_term="additive")
    base = base_reward(env_reward, log_d)
    main.fit(obs, gae(shaped, v, v, ones, zeros, G, LAM)[1].reshape(-1))
    aux.fit(obs, gae(base, v_aux, v_aux, ones, zeros, G, LAM)[1].reshape(-1))
  env_reward = rng.uniform(size=(T, B))
  base = base_reward(env_reward, log_d)
  value = (aux if kind == "aux_critic" else main).values(obs).reshape(T, B)
  return gae(base, value, value, ones, zeros, G, LAM)[0]


class AuxCriticTest(absltest.TestCase):

  def test_advantage_over_the_aux_critic_is_unbiased_everywhere_in_the_unroll(self):
    a = advantages("aux_critic")
    tenth = T // 10
    self.assertLess(abs(a.mean()), 0.15, a.mean())
    self.assertLess(abs(a[:tenth].mean() - a[-tenth:].mean()), 0.25)

  def test_the_shared_critic_variant_shows_the_bias(self):
    a = advantages("shared_critic")
    tenth = T // 10
    self.assertLess(a.mean(), -1.0)  # Short by the sigmoid term's mean at every step...
    self.assertLess(a[:tenth].mean(), a[-tenth:].mean() - 1.0)  # ...summed over the unroll.

  def test_fit_and_state(self):
    c = critic(0)
    obs = torch.randn(64, 3)
    targets = np.full(64, 2.0)
    first = c.fit(obs, targets)
    for _ in range(20):
      last = c.fit(obs, targets)
    self.assertLess(last, first)
    other = critic(5)
    other.restore(c.save())
    np.testing.assert_array_equal(other.values(obs), c.values(obs))

  def test_normalized_targets_answer_in_the_targets_units(self):
    # Returns in an environment's units (a few thousand): the normalized critic gets there in
    # the fits where the raw one is still far below.
    obs = torch.randn(256, 3)
    targets = 3000.0 + 100.0 * obs[:, 0].numpy()
    raw, normalized = critic(0), critic(0, normalize_targets=True)
    for _ in range(30):
      raw.fit(obs, targets)
      normalized.fit(obs, targets)
    error = lambda c: np.abs(c.values(obs) - targets).mean()
    self.assertLess(error(normalized), 30.0)
    self.assertGreater(error(raw), 10 * error(normalized))
    other = critic(5, normalize_targets=True)
    other.restore(normalized.save())
    np.testing.assert_array_equal(other.values(obs), normalized.values(obs))


if __name__ == "__main__":
  absltest.main()
