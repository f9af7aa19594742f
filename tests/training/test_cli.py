"""Configs from the shell: config strings and --config.* overrides through a fresh FlagValues."""

import pathlib

from absl import flags
from ml_collections import config_flags
from absl.testing import absltest

from rlff.training.config import resolve, validate
from rlff.errors import UserError

CONFIGS = pathlib.Path(__file__).resolve().parents[2] / "configs"


def parse(*argv):
  values = flags.FlagValues()
  argv = ["prog", *argv]
  holder = config_flags.DEFINE_config_file("config", str(CONFIGS / "walker.py"), "",
                                           flag_values=values, sys_argv=argv)
  values(argv)
  return holder.value


class FlagsTest(absltest.TestCase):

  def test_a_config_file_that_raises_is_reported_by_its_error(self):
    from rlff.training import cli
    error = ValueError("flag --sweep=s.py:x: Error whilst parsing config file:\n\n"
                       "Traceback (most recent call last):\n  File \"s.py\", line 3\n"
                       "ValueError: give SETTING,CANDIDATE; got 'x'\n")
    self.assertEqual(cli._first_line(error), "flag --sweep=s.py:x: Error whilst parsing config "
                     "file: ValueError: give SETTING,CANDIDATE; got 'x'")
    self.assertEqual(cli._first_line(ValueError("one\ntwo")), "one")

  def test_config_string_and_overrides_from_the_shell(self):
    config = parse(f"--config={CONFIGS / 'walker.py'}:alpha=15",
                   "--config.ppo.learning_rate=1e-4", "--config.network.policy_hidden=(32,32)")
    self.assertEqual(config.alpha, 15)
    self.assertEqual(config.ppo.learning_rate, 1e-4)
    self.assertEqual(tuple(config.network.policy_hidden), (32, 32))
    validate(config)

  def test_unknown_field_is_a_flag_error(self):
    with self.assertRaises((flags.Error, KeyError, AttributeError)):
      parse("--config.ppo.lr=1")

  def test_bad_type_is_a_flag_error(self):
    with self.assertRaises(flags.Error):
      parse("--config.alpha=abc")

  def test_method_defaults_are_filled_after_every_override(self):
    self.assertIsNone(parse().ppo.entropy_coef)
    self.assertEqual(resolve(parse()).ppo.entropy_coef, 0.01)  # rlff's own.
    config = resolve(parse(f"--config={CONFIGS / 'walker.py'}:method=ppo"))
    self.assertEqual(config.ppo.entropy_coef, 0.0)
    self.assertEqual(resolve(parse(f"--config={CONFIGS / 'walker.py'}:method=ppo",
                                   "--config.method=rlff")).ppo.entropy_coef, 0.01)
    self.assertEqual(resolve(parse("--config.ppo.entropy_coef=0.0")).ppo.entropy_coef, 0.0)
    config = parse()
    resolve(config)
    self.assertIsNone(config.ppo.entropy_coef)  # A copy is resolved, not the argument.

  def test_bad_value_from_the_shell_fails_validation(self):
    with self.assertRaisesRegex(UserError, "alpha must be an integer >= 1, got 0"):
      validate(parse("--config.alpha=0"))


if __name__ == "__main__":
  absltest.main()
