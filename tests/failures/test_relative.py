"""Failures relative to the run: the worst share of recent episodes by return and the steps
before each fall, the shuffled control's equal counts, and an exact resume; end to end, a run
whose failed share is about q and whose centred term pays nothing on average."""

import numpy as np
import torch
from absl.testing import absltest

from rlff.errors import UserError
from rlff.training import build
from rlff.training.config import resolve
from rlff.training.train import train
from rlff.failures.relative import RelativeFailures
from tests.helpers import read_metrics, tiny_config

OBS, ACT = 2, 1


def episodes(window: RelativeFailures, returns, fell=None, length: int = 10) -> None:
  """One environment's episodes of `length` steps each, fed as one rollout: episode k's
  observations are all k (so a step names its episode), its reward sums to returns[k]."""
  fell = fell or [False] * len(returns)
  n = len(returns) * length
  obs = np.repeat(np.arange(len(returns), dtype=np.float32), length)[:, None, None]
  obs = np.broadcast_to(obs, (n, 1, OBS)).copy()
  reward = np.repeat(np.asarray(returns, float) / length, length)[:, None]
  last = np.zeros((n, 1), bool)
  last[length - 1::length] = True
  discount = np.ones((n, 1))
  discount[length - 1::length, 0] = np.where(fell, 0.0, 1.0)
  window.add(obs, np.zeros((n, 1, ACT), np.float32), reward, discount, last)


def failed_episodes(window, samples=1000):
  (rest_obs, _, failed_obs, _, _), metrics = window.classes(samples)
  return sorted(set(failed_obs[:, 0].int().tolist())), set(rest_obs[:, 0].int().tolist()), metrics


def make(labels="worst", worst_share=0.25, fall_steps=0, window=8, seed=0):
  return RelativeFailures(OBS, ACT, 1, worst_share=worst_share, fall_steps=fall_steps,
                          window=window, labels=labels, seed=seed)


class RelativeFailuresTest(absltest.TestCase):

  def test_the_worst_share_by_return_is_failed_and_the_rest_is_not(self):
    window = make()
    episodes(window, [5.0, 1.0, 7.0, 3.0, 9.0, 0.5, 6.0, 8.0])
    failed, rest, metrics = failed_episodes(window)
    self.assertEqual(failed, [1, 5])  # The two lowest returns of eight (q = 0.25).
    self.assertEqual(rest, {0, 2, 3, 4, 6, 7})
    self.assertEqual(metrics["failures/failed_episode_share"], 0.25)
    self.assertEqual(metrics["failures/failed_step_share"], 0.25)
    self.assertEqual(metrics["failures/window_episodes"], 8.0)

  def test_ties_keep_the_share_at_q(self):
    """A sparse task's zero-return episodes: the share stays q, picked among the ties."""
    window = make(worst_share=0.25)
    episodes(window, [0.0] * 7 + [1.0])
    failed, _, metrics = failed_episodes(window)
    self.assertLen(failed, 2)
    self.assertNotIn(7, failed)
    self.assertEqual(metrics["failures/failed_episode_share"], 0.25)

  def test_the_steps_before_a_fall_are_failed(self):
    window = make(worst_share=0.125, fall_steps=3)
    episodes(window, [5.0, 1.0, 7.0, 3.0, 9.0, 4.0, 6.0, 8.0],
             fell=[False, False, True, False, False, False, False, False])
    (rest_obs, _, failed_obs, _, _), metrics = window.classes(1000)
    failed = failed_obs[:, 0].int().tolist()
    self.assertEqual(failed.count(1), 10)  # The worst episode, whole.
    self.assertEqual(failed.count(2), 3)   # The fall's last three steps.
    self.assertEqual(rest_obs[:, 0].int().tolist().count(2), 7)
    self.assertEqual(metrics["failures/failed_episode_share"], 0.125)
    self.assertAlmostEqual(metrics["failures/failed_step_share"], 13 / 80)

  def test_a_fall_shorter_than_twice_n_keeps_its_first_half_on_the_other_side(self):
    """Every episode falls within N steps, as a walker's do early on: each fall's second half
    is failed and its first half is not, so D has two classes from the first iteration."""
    window = make(worst_share=0.125, fall_steps=50)
    episodes(window, [5.0, 1.0, 7.0, 3.0, 9.0, 4.0, 6.0, 8.0], fell=[True] * 8, length=11)
    (rest_obs, _, failed_obs, _, _), metrics = window.classes(1000)
    failed, rest = failed_obs[:, 0].int().tolist(), rest_obs[:, 0].int().tolist()
    self.assertEqual(failed.count(1), 11)  # The worst episode, whole.
    for k in (0, 2, 3, 4, 5, 6, 7):
      self.assertEqual((failed.count(k), rest.count(k)), (5, 6))  # 11 // 2 steps failed.
    self.assertAlmostEqual(metrics["failures/failed_step_share"], (11 + 7 * 5) / 88)
    shuffled = make("shuffled", worst_share=0.125, fall_steps=50)
    episodes(shuffled, [5.0, 1.0, 7.0, 3.0, 9.0, 4.0, 6.0, 8.0], fell=[True] * 8, length=11)
    _, metrics = shuffled.classes(1000)
    self.assertLess(metrics["failures/failed_step_share"], 1.0)

  def test_the_shuffled_control_labels_as_many_but_not_by_return(self):
    returns = list(range(40))
    picked = []
    for seed in range(20):
      window = make("shuffled", worst_share=0.25, fall_steps=0, window=40, seed=seed)
      episodes(window, returns)
      failed, _, metrics = failed_episodes(window, samples=10_000)
      self.assertLen(failed, 10)
      self.assertEqual(metrics["failures/failed_episode_share"], 0.25)
      picked += failed
    self.assertGreater(np.mean(picked), 12)  # The worst rule would give exactly 0-9 (mean 4.5).

  def test_the_window_keeps_the_newest_episodes_and_episodes_span_rollouts(self):
    window = make(window=4)
    episodes(window, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    self.assertEqual([int(e["observations"][0, 0]) for e in window.episodes], [2, 3, 4, 5])
    split = make()
    obs = np.zeros((10, 1, OBS), np.float32)
    last = np.zeros((10, 1), bool)
    half = dict(action=np.zeros((5, 1, ACT), np.float32), reward=np.ones((5, 1)),
                discount=np.ones((5, 1)))
    split.add(obs[:5], last=last[:5], **half)
    self.assertEqual(split.episodes, [])
    last[9] = True
    split.add(obs[5:], last=last[5:], **half)
    self.assertLen(split.episodes, 1)
    self.assertEqual(split.episodes[0]["return"], 10.0)
    self.assertEqual(split.episodes[0]["observations"].shape[0], 10)

  def test_the_unseen_steps_are_the_last_rollouts_episodes_by_class(self):
    """What D has not trained on when it is judged: the episodes the last rollout brought in,
    each step under its label; the older ones D has met already."""
    window = make(window=12)
    episodes(window, [5.0, 1.0, 7.0, 3.0, 9.0, 0.5, 6.0, 8.0])
    episodes(window, [0.1, 4.0, 10.0, 2.0])  # Episodes 8-11 of the window, as obs 0-3.
    (_, _, failed_obs, _, unseen), _ = window.classes(1000)
    (rest_obs, _), (new_failed_obs, _) = unseen
    self.assertEqual(window.newest, 4)
    self.assertEqual(rest_obs.shape[0] + new_failed_obs.shape[0], 40)  # Four of 10 steps.
    # q = 0.25 of twelve: the three lowest returns (0.1, 0.5, 1.0); of the new, only 0.1's.
    self.assertEqual(set(new_failed_obs[:, 0].int().tolist()), {0})
    self.assertEqual(set(rest_obs[:, 0].int().tolist()), {1, 2, 3})
    self.assertEqual(failed_obs.shape[0], 30)

  def test_too_few_episodes_give_no_labels(self):
    window = make()
    episodes(window, [1.0, 2.0, 3.0])
    classes, metrics = window.classes(100)
    self.assertIsNone(classes)
    self.assertEqual(metrics, {"failures/window_episodes": 3.0})

  def test_save_and_restore_give_the_same_labels(self):
    window = make("shuffled", window=8)
    episodes(window, [0.0] * 8)
    state = window.save()
    again = make("shuffled", window=8, seed=5)
    again.restore(state)
    a, _ = window.classes(20)
    b, _ = again.classes(20)
    for x, y in zip(a, b):
      torch.testing.assert_close(x, y, rtol=0, atol=0)


class RewardScaleTest(absltest.TestCase):

  def test_unit_scale_until_a_reward_arrives_then_the_rms(self):
    from rlff.agent import ppo
    from rlff.methods.shaped import reward_scale
    moments = ppo.RunningMoments()
    moments.add(np.zeros(4096))
    self.assertEqual(reward_scale(moments, rewarded=False), 1.0)
    moments.add(np.full(4096, 2.0))
    self.assertAlmostEqual(reward_scale(moments, rewarded=True), np.sqrt(2.0), places=3)


class RelativeFailuresRunTest(absltest.TestCase):

  def config(self, **overrides):
    return tiny_config(**{"task": "Hopper-v5", "method": "rlff",
        "failures.relative": True, "failures.worst_share": 0.25, "failures.fall_steps": 5,
        "failures.window": 16, "shaping.failure_term": "centred",
        "shaping.use_advantage": False, "steps": 4 * 32 * 6, "eval.every_steps": 0,
        **overrides})

  def test_a_run_labels_about_q_and_its_term_pays_nothing_on_average(self):
    run_dir = self.create_tempdir().full_path
    train(self.config(), run_dir, tensorboard=False)
    rows = [r for r in read_metrics(run_dir) if r["failures/failed_episode_share"]]
    self.assertNotEmpty(rows)  # Random hoppers fall within tens of steps: labels from the start.
    for row in rows:
      n = float(row["failures/window_episodes"])  # round(q n) of n episodes: q to 1 / 2n.
      self.assertAlmostEqual(float(row["failures/failed_episode_share"]), 0.25,
                             delta=0.5 / n + 1e-9)
      self.assertAlmostEqual(float(row["reward/disc_bonus"]), 0.0, places=6)
      self.assertNotEqual(row["disc/accuracy_policy"], "")
    # Hoppers fall every few dozen steps, so every rollout brings unseen steps of both classes
    # once D has trained (a row's D was judged on them before its update).
    heldout = [float(r[f"disc/heldout_accuracy_{c}"]) for r in rows[1:]
               for c in ("policy", "reference")]
    self.assertNotEmpty(heldout)
    self.assertTrue(all(0.0 <= a <= 1.0 for a in heldout))

  def test_it_needs_no_reference_data_and_refuses_with_own_episodes(self):
    self.assertIsNone(build.reference_tensors(self.config()))
    with self.assertRaisesRegex(UserError, "two rules for the run's own failures"):
      resolve(self.config(**{"failures.own_episodes": True}))
    with self.assertRaisesRegex(UserError, "failures.relative is for methods trained against "
                                "failures; ppo is not"):
      resolve(self.config(method="ppo"))


if __name__ == "__main__":
  absltest.main()


class ContrastTest(absltest.TestCase):
  """With other_class="best", D's other class is the window's best episodes, not the rest."""

  def test_the_other_class_is_the_best_episodes(self):
    window = RelativeFailures(OBS, ACT, 1, worst_share=0.25, fall_steps=0, window=8,
                              labels="worst", seed=0, other_class="best")
    for k in range(8):  # Eight 2-step episodes, returns 0..7, each observation its return.
      obs = np.full((2, 1, OBS), float(k), np.float32)
      reward = np.array([[0.0], [float(k)]])
      window.add(obs, np.zeros((2, 1, ACT), np.float32), reward, np.ones((2, 1)),
                 np.array([[0.0], [1.0]]))
    (best_obs, _, failed_obs, _, _), _ = window.classes(100)
    self.assertEqual(sorted(set(best_obs[:, 0].tolist())), [6.0, 7.0])
    self.assertEqual(sorted(set(failed_obs[:, 0].tolist())), [0.0, 1.0])
