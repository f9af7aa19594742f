"""Each method's reward against a hand computation on a tiny batch, with the sign of each term."""

import inspect
import math

import numpy as np
from absl.testing import absltest

from rlff.agent.gae import gae
from rlff.methods import registry, rewards

G, LAM = 0.9, 0.8


def batch():
  # T=3 steps, B=2 envs; env 1's episode terminates after step 2 (discount 0).
  return dict(
      env_reward=np.array([[1.0, 0.0], [0.0, 2.0], [3.0, 0.5]]),
      log_d=np.log(np.array([[0.9, 0.2], [0.5, 0.7], [0.1, 0.6]])),
      value=np.array([[0.5, 1.0], [0.2, 0.3], [0.1, 0.0]]),
      next_value=np.array([[0.2, 0.3], [0.1, 9.0], [0.4, 0.1]]),
      aux_value=np.array([[0.5, 1.0], [0.2, 0.3], [0.1, 0.0]]),
      aux_next_value=np.array([[0.2, 0.3], [0.1, 9.0], [0.4, 0.1]]),
      discount=np.array([[1.0, 1.0], [1.0, 0.0], [1.0, 1.0]]),
      last=np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]),
      gamma=G, gae_lambda=LAM, log_d_next=None, env_reward_scale=1.0,
      logit_d=np.array([[2.0, -1.5], [0.0, 0.8], [-2.2, 0.4]]))


def call(name, b, **shaping):
  """The method's reward as the learner's relabeller calls it: its inputs, by name, from the
  batch, and its config.shaping fields (defaults unless given)."""
  method = registry.get(name)
  params = {k: shaping.get(k, registry.SHAPING[k].default) for k in method.parameters}
  return method.reward(*(b[k] for k in method.inputs), **params)


def sig(x):
  return 1.0 / (1.0 + math.exp(-x))


class RewardTest(absltest.TestCase):

  def test_functions_take_no_catch_all(self):
    for method in registry.METHODS.values():
      kinds = {p.kind for p in inspect.signature(method.reward).parameters.values()}
      self.assertNotIn(inspect.Parameter.VAR_KEYWORD, kinds, method.name)
    with self.assertRaises(TypeError):  # A misspelt parameter is an error, not ignored.
      rewards.pofd_reward(np.zeros(2), np.zeros(2), lamda1=0.1)

  def test_ppo_is_the_env_reward(self):
    b = batch()
    reward, metrics = call("ppo", b)
    np.testing.assert_array_equal(reward, b["env_reward"])
    self.assertEqual(metrics, {})

  def test_rlff_by_hand(self):
    b = batch()
    reward, metrics = call("rlff", b, lambda1=0.1)  # aux_value == value in this batch.
    # Advantage of env 0 on r + 0.1 log D, by hand (no episode end).
    r0 = [1.0 + 0.1 * math.log(0.9), 0.1 * math.log(0.5), 3.0 + 0.1 * math.log(0.1)]
    v0, nv0 = [0.5, 0.2, 0.1], [0.2, 0.1, 0.4]
    d = [r0[t] + G * nv0[t] - v0[t] for t in range(3)]
    a2 = d[2]
    a1 = d[1] + G * LAM * a2
    a0 = d[0] + G * LAM * a1
    np.testing.assert_allclose(reward[:, 0], [r0[0] + sig(a0), r0[1] + sig(a1), r0[2] + sig(a2)],
                               rtol=1e-6)
    # Env 1: step 1 terminates, so step 1's advantage does not bootstrap (V(s')=9 is ignored)
    # and step 0's does not see step 2.
    r1 = [0.1 * math.log(0.2), 2.0 + 0.1 * math.log(0.7), 0.5 + 0.1 * math.log(0.6)]
    a1_1 = r1[1] - 0.3
    a1_0 = r1[0] + G * 0.3 - 1.0 + G * LAM * a1_1
    a1_2 = r1[2] + G * 0.1 - 0.0
    np.testing.assert_allclose(reward[:, 1], [r1[0] + sig(a1_0), r1[1] + sig(a1_1),
                                              r1[2] + sig(a1_2)], rtol=1e-6)
    self.assertAlmostEqual(metrics["reward/disc_bonus"], float(np.mean(0.1 * b["log_d"])))
    self.assertLess(metrics["reward/disc_bonus"], 0.0)  # log D < 0: the bonus is a penalty...
    self.assertGreater(metrics["reward/advantage_bonus"], 0.0)  # ...sigmoid is always positive.

  def test_rlff_advantage_is_gae_over_the_aux_critic_without_the_sigmoid_term(self):
    b = batch()
    b["value"], b["next_value"] = b["value"] + 5.0, b["next_value"] - 3.0  # Must be ignored.
    reward, _ = call("rlff", b, lambda1=0.1)
    base = b["env_reward"] + 0.1 * b["log_d"]
    advantage, _ = gae(base, b["aux_value"], b["aux_next_value"], b["discount"], b["last"],
                       G, LAM)
    np.testing.assert_allclose(reward - base, rewards.sigmoid(advantage), rtol=1e-6)

  def test_rlff_shared_critic_variant_uses_the_main_critic(self):
    b = batch()
    b["aux_value"], b["aux_next_value"] = b["aux_value"] + 5.0, b["aux_next_value"] - 3.0
    reward, _ = call("rlff", b, lambda1=0.1, advantage="shared_critic")
    base = b["env_reward"] + 0.1 * b["log_d"]
    advantage, _ = gae(base, b["value"], b["next_value"], b["discount"], b["last"], G, LAM)
    np.testing.assert_allclose(reward - base, rewards.sigmoid(advantage), rtol=1e-6)

  def test_rlff_normalized_advantage(self):
    b = batch()
    reward, metrics = call("rlff", b, lambda1=0.1, normalize_advantage=True)
    base = b["env_reward"] + 0.1 * b["log_d"]
    a, _ = gae(base, b["aux_value"], b["aux_next_value"], b["discount"], b["last"], G, LAM)
    np.testing.assert_allclose(reward - base, rewards.sigmoid((a - a.mean()) / a.std()), rtol=1e-5)
    self.assertAlmostEqual(metrics["reward/advantage_bonus_std"],
                           float(rewards.sigmoid((a - a.mean()) / a.std()).std()), places=6)

  def test_diagnostics_and_scale_ratios(self):
    b = batch()
    _, metrics = call("rlff", b, lambda1=0.1)
    bonus = rewards.sigmoid(gae(b["env_reward"] + 0.1 * b["log_d"], b["aux_value"],
                                b["aux_next_value"], b["discount"], b["last"], G, LAM)[0])
    self.assertAlmostEqual(metrics["reward/advantage_bonus_first_tenth"], float(bonus[0].mean()))
    self.assertAlmostEqual(metrics["reward/advantage_bonus_last_tenth"], float(bonus[-1].mean()))
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))
    self.assertAlmostEqual(metrics["reward/advantage_bonus_scale_ratio"],
                           rms(bonus) / rms(b["env_reward"]), places=6)
    self.assertAlmostEqual(metrics["reward/disc_bonus_scale_ratio"],
                           rms(0.1 * b["log_d"]) / rms(b["env_reward"]), places=6)
    self.assertEqual(rewards.scale_ratio(np.ones(3), np.zeros(3)), float("inf"))

  def test_constant_bonus(self):
    b = batch()
    reward, metrics = call("ppo-bonus", b, bonus=0.3)
    np.testing.assert_allclose(reward, b["env_reward"] + 0.3, rtol=1e-6)
    self.assertEqual(metrics["reward/constant_bonus"], 0.3)

  def test_rlff_is_higher_where_d_is_higher(self):
    b = batch()
    b["log_d"] = np.log(np.full((3, 2), 0.2))
    low, _ = call("rlff", b, lambda1=0.1, use_advantage=False)
    b["log_d"] = np.log(np.full((3, 2), 0.9))
    high, _ = call("rlff", b, lambda1=0.1, use_advantage=False)
    self.assertTrue(np.all(high > low))  # Unlike the failures (D -> 1) is rewarded.

  def test_rlff_switches_remove_exactly_their_term(self):
    b = batch()
    full, _ = call("rlff", b, lambda1=0.1)
    no_adv, m1 = call("rlff", b, lambda1=0.1, use_advantage=False)
    np.testing.assert_allclose(no_adv, b["env_reward"] + 0.1 * b["log_d"], rtol=1e-6)
    self.assertEqual(m1["reward/advantage_bonus"], 0.0)
    no_disc, m2 = call("rlff", b, lambda1=0.1, use_discriminator=False)
    advantage, _ = gae(b["env_reward"], b["value"], b["next_value"], b["discount"],
                       b["last"], G, LAM)
    np.testing.assert_allclose(no_disc, b["env_reward"] + rewards.sigmoid(advantage), rtol=1e-6)
    self.assertEqual(m2["reward/disc_bonus"], 0.0)
    neither, _ = call("rlff", b, lambda1=0.1, use_advantage=False, use_discriminator=False)
    np.testing.assert_allclose(neither, b["env_reward"])
    self.assertFalse(np.allclose(full, no_adv))

  def test_centred_advantage_term_has_mean_zero_and_the_reward_scale(self):
    rng = np.random.default_rng(0)
    a = rng.normal(0.3, 5.0, size=(128, 32))  # Any units: the term divides by A's std.
    for scale, beta in ((1.0, 1.0), (40.0, 0.5)):
      term = rewards.advantage_term(a - a.mean(), scale, advantage_form="centred", beta=beta,
                                    normalize_advantage=False)
      self.assertLess(abs(term.mean()), 0.01 * beta * scale)
      self.assertLessEqual(np.abs(term).max(), beta * scale / 2)
      # sigmoid(z) - 1/2 for z ~ N(0, 1) has std 0.21: the term's scale is beta s_r 0.21.
      self.assertAlmostEqual(term.std() / (beta * scale), 0.21, delta=0.01)
      np.testing.assert_array_equal(np.sign(term), np.sign(a - a.mean()))  # Odd in A.
    paper = rewards.advantage_term(a - a.mean(), 1.0, advantage_form="sigmoid", beta=1.0,
                                   normalize_advantage=False)
    self.assertGreater(paper.mean(), 0.45)  # The paper's: an alive bonus of about 1/2.

  def test_centred_rlff_reads_the_env_reward_scale(self):
    b = batch()
    one, _ = call("rlff", b, advantage_form="centred")
    b["env_reward_scale"] = 3.0
    three, _ = call("rlff", b, advantage_form="centred")
    base = rewards.rlff_base_reward(b["env_reward"], b["log_d"], None, None, b["discount"], G,
                                    b["env_reward_scale"], lambda1=0.1, use_discriminator=True,
                                    failure_term="additive")
    np.testing.assert_allclose(three - base, 3.0 * (one - base), rtol=1e-5, atol=1e-6)

  def test_potential_failure_term_telescopes_over_an_episode(self):
    rng = np.random.default_rng(1)
    log_d_states = np.log(rng.uniform(0.05, 0.95, size=11))  # log D(s_0) ... log D(s_10).
    lambda1 = 0.3
    for terminated in (False, True):
      discount = np.ones(10)
      discount[-1] = 0.0 if terminated else 1.0
      f = rewards.failure_shaping(log_d_states[:-1], log_d_states[1:], None, discount, G, 1.0,
                                  lambda1=lambda1, failure_term="potential")
      phi = lambda1 * log_d_states
      end = 0.0 if terminated else G**10 * phi[-1]  # A termination's absorbing state: Phi = 0.
      self.assertAlmostEqual(float(np.sum(G ** np.arange(10) * f)), end - phi[0], places=12)
    additive = rewards.failure_shaping(log_d_states[:-1], None, None, None, G, 1.0,
                                       lambda1=lambda1, failure_term="additive")
    self.assertTrue(np.all(additive < 0))  # The paper's: a cost on every step survived.

  def test_pofd_by_hand_and_sign(self):
    b = batch()
    reward, metrics = call("pofd", b, lambda1=0.1)
    np.testing.assert_allclose(reward, b["env_reward"] - 0.1 * b["log_d"], rtol=1e-6)
    self.assertGreater(metrics["reward/disc_bonus"], 0.0)
    # Expert-like pairs (D -> 0, label 0 = expert) earn more.
    b["log_d"] = np.log(np.full((3, 2), 0.1))
    expert_like, _ = call("pofd", b, lambda1=0.1)
    b["log_d"] = np.log(np.full((3, 2), 0.9))
    policy_like, _ = call("pofd", b, lambda1=0.1)
    self.assertTrue(np.all(expert_like > policy_like))

  def test_gail_by_hand(self):
    b = batch()
    reward, _ = call("gail", b, env_reward_coef=0.0)
    np.testing.assert_allclose(reward, -b["log_d"], rtol=1e-6)
    reward, _ = call("gail", b, env_reward_coef=0.5)
    np.testing.assert_allclose(reward, 0.5 * b["env_reward"] - b["log_d"], rtol=1e-6)


class EpisodicRewardsTest(absltest.TestCase):
  """The field's methods for episodic reward, each against its equation."""

  def test_self_imitation_by_hand_in_both_forms(self):
    b = batch()
    r, terms = call("self-imitation", b)  # GASIL's: r - lambda1 log D, >= r everywhere.
    np.testing.assert_allclose(r, b["env_reward"] - 0.1 * b["log_d"], rtol=1e-6)
    self.assertTrue((r >= b["env_reward"] - 1e-6).all())
    self.assertAlmostEqual(terms["reward/disc_bonus"], float(np.mean(-0.1 * b["log_d"])), 6)
    b["env_reward_scale"] = 2.0
    r, _ = call("self-imitation", b, imitation_form="centred")
    logit = b["logit_d"]
    np.testing.assert_allclose(r, b["env_reward"] - 0.1 * 2.0 * (logit - logit.mean()),
                               rtol=1e-6)
    self.assertAlmostEqual(float((r - b["env_reward"]).mean()), 0.0, 6)  # Pays for nothing.
    # Toward the best episodes: where D says "like them" (a low logit), the reward is higher.
    self.assertGreater(r[2, 0] - b["env_reward"][2, 0], r[0, 0] - b["env_reward"][0, 0])

  def test_ircr_is_its_guidance_and_rrd_its_model_with_or_without_r(self):
    b = {**batch(), "guidance_reward": np.array([[0.2, 1.0], [0.0, 0.5], [0.7, 0.1]]),
         "model_reward": np.array([[0.3, -0.1], [0.0, 0.2], [1.5, 0.0]])}
    r, terms = call("ircr", b)
    np.testing.assert_allclose(r, b["guidance_reward"], rtol=1e-6)
    self.assertAlmostEqual(terms["reward/guidance"], float(b["guidance_reward"].mean()), 6)
    np.testing.assert_allclose(call("rrd", b)[0], b["model_reward"], rtol=1e-6)
    np.testing.assert_allclose(call("rrd", b, rrd_with_env_reward=True)[0],
                               b["env_reward"] + b["model_reward"], rtol=1e-6)

  def test_sil_relabels_nothing(self):
    b = batch()
    np.testing.assert_array_equal(call("sil", b)[0], b["env_reward"])
    self.assertTrue(registry.get("sil").adds_loss)


class PotentialTermTest(absltest.TestCase):
  """Why the potential form of the failure term cannot move the policy: under GAE it is a change
  of baseline. GAE of r + F, F = gamma d Phi(s') - Phi(s), over a critic V is exactly GAE of r
  over V + Phi, so a critic fitted to the shaped return learns V - Phi and cancels the term
  (RESULTS.md, "Do failures help?")."""

  def test_gae_of_the_shaped_reward_is_gae_over_a_shifted_critic(self):
    rng = np.random.default_rng(3)
    shape = (64, 8)
    reward, value, next_value = (rng.normal(size=shape) for _ in range(3))
    log_d, log_d_next = np.log(rng.uniform(0.05, 0.95, (2, *shape)))
    last = rng.uniform(size=shape) < 0.05
    discount = np.where(last & (rng.uniform(size=shape) < 0.5), 0.0, 1.0)  # Falls and limits.
    lambda1 = 0.1
    shaped = reward + rewards.failure_shaping(log_d, log_d_next, None, discount, G, 1.0,
                                              lambda1=lambda1, failure_term="potential")
    phi, phi_next = lambda1 * log_d, lambda1 * log_d_next
    a_shaped, _ = gae(shaped, value, next_value, discount, last, G, LAM)
    a_shifted, _ = gae(reward, value + phi, next_value + phi_next, discount, last, G, LAM)
    np.testing.assert_allclose(a_shaped, a_shifted, rtol=0, atol=1e-12)
    # The additive form is no such shift: it changes the advantages.
    additive = reward + rewards.failure_shaping(log_d, log_d_next, None, discount, G, 1.0,
                                                lambda1=lambda1, failure_term="additive")
    a_additive, _ = gae(additive, value, next_value, discount, last, G, LAM)
    self.assertGreater(np.abs(a_additive - a_shifted).max(), 0.1)


if __name__ == "__main__":
  absltest.main()
