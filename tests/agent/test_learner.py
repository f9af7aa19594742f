"""The learner: hands the method the environment reward it asks for, in the critic's units,
updates on the relabelled reward, anneals its learning rate, and saves the method's state."""


import ml_collections
import numpy as np
import torch
from absl.testing import absltest

from configs.base import get_base_config
from rlff.agent.learner import Learner
from rlff.agent.networks import Agent
from rlff.agent.rollout import Rollout


class FakeRelabeller:
  """Records what it is given; returns the env reward plus a constant."""

  def __init__(self, env_reward="sparse", bonus=0.0):
    self.env_reward, self.bonus, self.seen, self.state = env_reward, bonus, [], {"n": 0}

  def relabel(self, inputs):
    self.seen.append(inputs)
    self.state["n"] += 1
    return (inputs.env_reward + self.bonus).astype(np.float32), {"reward/fake": self.bonus}

  def after_update(self, agent, optimizer, max_grad_norm):
    self.after_updates = getattr(self, "after_updates", 0) + 1
    return {"loss/fake": 0.0}

  def save(self):
    return dict(self.state)

  def restore(self, state):
    self.state = dict(state)


def rollout(seed=0, t=8, b=2):
  rng = np.random.default_rng(seed)
  r = Rollout.zeros(t, b, 3, 1)
  r.observation[...] = rng.normal(size=r.observation.shape)
  r.next_observation[...] = rng.normal(size=r.observation.shape)
  r.action[...] = rng.normal(size=r.action.shape)
  r.log_prob[...] = -1.0
  r.reward[...] = np.where(np.arange(t)[:, None] % 4 == 3, 4.0, 0.0)
  r.dense_reward[...] = 1.0
  r.discount[...] = 1.0
  return r


def ppo_config(**changes) -> ml_collections.ConfigDict:
  c = get_base_config().ppo
  c.entropy_coef = 0.0
  c.num_minibatches, c.epochs = 2, 2
  for key, value in changes.items():
    c[key] = value
  return c


def make_learner(relabeller, iterations=4, **changes):
  torch.manual_seed(0)
  return Learner(Agent(3, 1, (8,), (8,)), ppo_config(**changes), 2, iterations, relabeller, 0)


class LearnerTest(absltest.TestCase):

  def test_the_method_gets_the_reward_it_is_defined_on(self):
    for kind, field in (("sparse", "reward"), ("dense", "dense_reward")):
      relabeller = FakeRelabeller(kind)
      learner = make_learner(relabeller, scale_rewards=False)
      r = rollout()
      metrics = learner.step(r)
      np.testing.assert_array_equal(relabeller.seen[0].env_reward, getattr(r, field))
      self.assertEqual(metrics["reward/fake"], 0.0)
      self.assertAlmostEqual(metrics["reward/env"], float(getattr(r, field).mean()))

  def test_values_are_the_critics_in_the_rewards_units(self):
    relabeller = FakeRelabeller()
    learner = make_learner(relabeller)
    r = rollout()
    with torch.no_grad():
      want = learner.agent.value_of(torch.from_numpy(r.observation)).numpy()
    learner.step(r)
    seen = relabeller.seen[0]
    np.testing.assert_allclose(seen.value, want, rtol=1e-6)
    self.assertLess(np.abs(seen.env_reward).max(), 4.0)  # Scaled by the return's running std.
    self.assertEqual((seen.gamma, seen.gae_lambda), (0.99, 0.95))

  def test_a_relabelled_reward_changes_the_update(self):
    a, b = make_learner(FakeRelabeller()), make_learner(FakeRelabeller(bonus=1.0))
    a.step(rollout())
    b.step(rollout())
    self.assertFalse(torch.equal(a.agent.value[0].weight, b.agent.value[0].weight))

  def test_learning_rate_anneals_to_zero(self):
    learner = make_learner(FakeRelabeller(), iterations=4)
    rates = [learner.step(rollout(i))["ppo/learning_rate"] for i in range(4)]
    np.testing.assert_allclose(rates, [1e-3, 7.5e-4, 5e-4, 2.5e-4])

  def test_the_methods_own_loss_comes_after_ppos_epochs_once_an_iteration(self):
    relabeller = FakeRelabeller()
    learner = make_learner(relabeller)
    metrics = learner.step(rollout())
    self.assertEqual(relabeller.after_updates, 1)
    self.assertIn("loss/fake", metrics)

  def test_state_includes_the_method(self):
    relabeller = FakeRelabeller()
    learner = make_learner(relabeller)
    learner.step(rollout())
    state = learner.save()
    self.assertEqual(state["relabeller"], {"n": 1})
    other = make_learner(FakeRelabeller())
    other.restore(state)
    self.assertEqual(other.relabeller.state, {"n": 1})
    self.assertEqual(other.iteration, 1)


if __name__ == "__main__":
  absltest.main()
