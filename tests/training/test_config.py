"""Config strings, the domain config files, and every validation error."""

import pathlib
from unittest import mock

from absl.testing import absltest, parameterized

from configs import base, walker
from rlff.training.config import validate
from rlff.errors import UserError
from rlff.methods import registry

CONFIGS = pathlib.Path(__file__).resolve().parents[2] / "configs"


class ConfigStringTest(absltest.TestCase):

  def test_defaults(self):
    config = walker.get_config()
    self.assertEqual((config.task, config.method, config.alpha, config.seed, config.steps),
                     ("walker-walk", "rlff", 1, 0, 1_000_000))

  def test_short_keys(self):
    config = walker.get_config("alpha=15,seed=3,steps=2e5,task=run,sparse_mode=sample")
    self.assertEqual((config.alpha, config.seed, config.steps, config.task, config.sparse_mode),
                     (15, 3, 200_000, "walker-run", "sample"))

  def test_a_variant_sets_its_fields_and_later_items_win(self):
    variants = {"ppo-dense": {"method": "ppo", "alpha": 1},
                "rlff-x": {"method": "rlff", "shaping": {"beta": 2.5},
                           "discriminator": {"state_only": True}}}
    with mock.patch.dict(registry.VARIANTS, variants, clear=True):
      config = walker.get_config("alpha=15,method=rlff-x,seed=2")
      self.assertEqual((config.method, config.alpha, config.seed, config.shaping.beta,
                        config.discriminator.state_only), ("rlff", 15, 2, 2.5, True))
      self.assertEqual((walker.get_config("alpha=15,method=ppo-dense").alpha,
                        walker.get_config("method=ppo-dense,alpha=15").alpha), (1, 15))
      self.assertEqual(config.variant, "rlff-x")  # The config string's: it names the directory.
      self.assertEqual(walker.get_config("method=rlff-x,method=rlff").variant, "")
      config = walker.get_config("method=rlff-x")
      config.method = "ppo"
      with self.assertRaisesRegex(UserError, "'rlff-x' is not a registered variant of method"):
        validate(config)
      config = walker.get_config()
      config.method = "rlff-x"  # As --config.method=rlff-x sets it: the fields would be lost.
      with self.assertRaisesRegex(UserError, "'rlff-x' is a variant .*:method=rlff-x"):
        validate(config)

  def test_full_task_name(self):
    self.assertEqual(walker.get_config("task=walker-stand").task, "walker-stand")

  def test_each_domain_file(self):
    for domain, task in [("cheetah", "cheetah-run"), ("hopper", "hopper-hop"),
                         ("humanoid", "humanoid-walk"), ("walker", "walker-walk")]:
      module = __import__(f"configs.{domain}", fromlist=["get_config"])
      self.assertEqual(module.get_config().task, task)

  def test_each_gymnasium_file(self):
    for name, task in [("halfcheetah", "HalfCheetah-v5"), ("hopper", "Hopper-v5"),
                       ("walker2d", "Walker2d-v5"), ("humanoid", "Humanoid-v5")]:
      module = __import__(f"configs.gym.{name}", fromlist=["get_config"])
      config = module.get_config("alpha=10,seed=3")
      self.assertEqual((config.task, config.alpha, config.seed), (task, 10, 3))
      self.assertTrue(config.gym.terminate_when_unhealthy)
    with self.assertRaisesRegex(UserError, "unknown Gymnasium MuJoCo task 'Walker2d-v9'"):
      __import__("configs.gym.walker2d", fromlist=["x"]).get_config("task=Walker2d-v9")


class ValidationTest(parameterized.TestCase):

  @parameterized.parameters(
      ("alpha=0", "alpha must be an integer >= 1, got 0"),
      ("alpha=-3", "alpha must be an integer >= 1, got -3"),
      ("alpha=1.5", r"config alpha='1.5': expected an integer"),
      ("alpha=x", r"config alpha='x': expected an integer"),
      ("steps=0", "steps must be a positive integer, got 0"),
      ("steps=-10", "steps must be a positive integer, got -10"),
      ("seed=-1", "seed must be a non-negative integer, got -1"),
      ("task=fly", "unknown task 'walker-fly'; expected one of the dm_control suite tasks"),
      ("task=cheetah-fly", "unknown task 'cheetah-fly'"),
      ("method=sac", "unknown method 'sac'; expected one of rlff, ppo, pofd, gail"),
      ("sparse_mode=sum", "sparse_mode must be one of accumulate, sample, got 'sum'"),
      ("foo=1", "unknown config key 'foo'; allowed keys: alpha, method, seed, task, steps"),
      ("alpha", "config string item 'alpha': expected key=value"),
  )
  def test_config_string_errors(self, arg, message):
    with self.assertRaisesRegex(UserError, message):
      walker.get_config(arg)

  @parameterized.parameters(
      ("ppo.epochs", 0, "ppo.epochs must be an integer >= 1"),
      ("ppo.num_minibatches", 10**6, "ppo.num_minibatches=1000000 does not divide the batch"),
      ("ppo.learning_rate", 0.0, "ppo.learning_rate must be > 0"),
      ("ppo.gamma", 1.5, r"ppo.gamma must be in \(0, 1\]"),
      ("ppo.gae_lambda", -0.1, r"ppo.gae_lambda must be in \[0, 1\]"),
      ("ppo.entropy_coef", -1.0, "ppo.entropy_coef must be >= 0"),
      ("network.activation", "gelu", "network.activation must be one of tanh, relu, elu"),
      ("network.policy_hidden", (), "network.policy_hidden must be a non-empty tuple"),
      ("runtime.kind", "mpi", "runtime.kind must be one of inprocess, processes, ray"),
      ("runtime.num_actors", 0, r"runtime.num_actors must be an integer in \[1, ppo.num_envs=32\]"),
      ("runtime.policy_lag", 2, r"runtime.policy_lag must be one of 0, 1 \(0: synchronous"),
      ("runtime.actor_timeout_s", -1.0, r"runtime.actor_timeout_s must be >= 0 \(0 = measured\)"),
      ("eval.episodes", 0, "eval.episodes must be an integer >= 1"),
      ("checkpoint.keep", 0, "checkpoint.keep must be an integer >= 1"),
      ("shaping.lambda1", -0.1, "shaping.lambda1 must be >= 0"),
      ("shaping.bonus", float("nan"), "shaping.bonus must be a finite number"),
      ("discriminator.hidden", (0,), "discriminator.hidden must be a non-empty tuple"),
      ("discriminator.learning_rate", 0.0, "discriminator.learning_rate must be > 0"),
      ("discriminator.batch_size", 1, "discriminator.batch_size must be an integer >= 2"),
      ("discriminator.gradient_penalty", -1.0, "discriminator.gradient_penalty must be >= 0"),
      ("failures.margin", -1.0, "failures.margin must be >= 0"),
      ("failures.own_margin", -1.0, "failures.own_margin must be >= 0"),
      ("discriminator.label_smoothing", 0.5,
       r"discriminator.label_smoothing must be in \[0, 0.5\)"),
      ("shaping.advantage_form", "tanh", "shaping.advantage_form must be one of sigmoid, centred"),
      ("shaping.failure_term", "potential", "shaping.failure_term=potential needs "
                                            "discriminator.state_only=true"),
      ("runtime.layout", "fast", "runtime.layout must be one of auto, fixed"),
  )
  def test_field_errors(self, field, value, message):
    config = base.get_base_config()
    group, name = field.split(".")
    config[group][name] = value
    with self.assertRaisesRegex(UserError, message):
      validate(config)


  def test_a_bonus_may_be_a_cost(self):
    config = base.get_base_config()
    config.method, config.shaping.bonus = "ppo-bonus", -0.000063
    self.assertEqual(validate(config).shaping.bonus, -0.000063)

  def test_own_failures_are_for_methods_trained_against_failures(self):
    config = base.get_base_config()
    config.method, config.failures.own_episodes = "pofd", True
    with self.assertRaisesRegex(UserError, "failures.own_episodes is for methods trained "
                                           "against failures; pofd is not"):
      validate(config)

  def test_errors_are_one_line(self):
    for arg in ["alpha=0", "task=fly", "foo=1", "method=sac"]:
      with self.assertRaises(UserError, msg=arg) as raised:
        walker.get_config(arg)
      self.assertNotIn("\n", str(raised.exception), arg)


if __name__ == "__main__":
  absltest.main()
