"""The method registry: the table, its checks, and the README's methods table made from it
(adding a method, followed end to end: tests/test_extending.py)."""

import os

from absl.testing import absltest

from rlff.training.config import resolve
from rlff.methods import registry, rewards
from tests.helpers import ROOT


class RegistryTest(absltest.TestCase):

  def test_the_table(self):
    """The entries this test knows are as declared; any other is held to the registry's rules
    (every entry passed Method's checks when declared), so a new method needs no edit here."""
    known = {"ppo": (None, "sparse"), "rlff": ("failures", "sparse"), "pofd": ("demos", "sparse"),
             "gail": ("demos", "dense"), "ppo-bonus": (None, "sparse")}
    self.assertLessEqual(known.keys(), registry.METHODS.keys())
    for name, method in registry.METHODS.items():
      self.assertEqual(method.name, name)
      self.assertIn(method.reference, (None, *registry.REFERENCES), name)
      self.assertIn(method.env_reward, registry.ENV_REWARDS, name)
      self.assertTrue(method.equation and method.description, name)
      if name in known:
        self.assertEqual((method.reference, method.env_reward), known[name], name)
    self.assertEqual(registry.get("rlff").parameters,
                     ("lambda1", "use_discriminator", "use_advantage", "advantage",
                      "normalize_advantage", "advantage_form", "beta", "failure_term"))
    self.assertIs(registry.get("rlff").aux_reward, rewards.rlff_base_reward)
    self.assertEqual(registry.get("gail").inputs, ("env_reward", "log_d"))
    self.assertEqual(registry.defaults("rlff"), {"ppo.entropy_coef": 0.01})
    self.assertEqual(registry.defaults("ppo"), {"ppo.entropy_coef": 0.0})
    self.assertEqual(registry.VARIANTS["ppo-dense"], {"method": "ppo", "alpha": 1})
    self.assertIn("reward/advantage_bonus", registry.metric_names())

  def test_the_readme_lists_every_method_as_the_registry_declares_it(self):
    """RLFF_UPDATE_README=1 writes the registry's table into README.md first (a new method)."""
    path = ROOT / "README.md"
    if os.environ.get("RLFF_UPDATE_README"):
      path.write_text(registry.with_markdown_table(path.read_text()))
    readme = path.read_text()
    self.assertIn(registry.markdown_table(), readme,
                  "README.md's methods table differs from the registry's: run "
                  "RLFF_UPDATE_README=1 python -m pytest tests/methods/test_registry.py")
    self.assertIn(registry.variants_markdown_table(), readme,
                  "README.md's variants table differs from the registry's: the same command")
    for name in (*registry.METHODS, *registry.VARIANTS):
      self.assertIn(f"| `{name}` |", readme)

  def test_entries_are_checked(self):
    def misspelt(env_reward, *, lamda1):
      return env_reward, {}
    with self.assertRaisesRegex(ValueError, r"takes \['lamda1'\]"):
      registry.Method("bad", misspelt)
    with self.assertRaisesRegex(ValueError, "needs reference data"):
      registry.Method("bad", rewards.pofd_reward)
    with self.assertRaisesRegex(ValueError, "env_reward must be one of"):
      registry.Method("bad", rewards.ppo_reward, env_reward="both")
    with self.assertRaisesRegex(ValueError, "reads aux_value needs an aux_reward"):
      registry.Method("bad", rewards.rlff_reward, reference="failures")

  def test_every_variant_is_a_valid_config_on_both_benchmarks(self):
    from configs import walker
    from configs.gym import hopper
    for name in registry.VARIANTS:
      for domain in (walker, hopper):
        config = registry.flatten(resolve(domain.get_config(f"method={name}")).to_dict())
        for key, value in registry.variant_fields(name).items():
          self.assertEqual(config[key], value, f"{name}: {key}")

  def test_rlff_plus_is_the_tuning_candidate_it_was_chosen_as(self):
    from configs.sweeps import failures_tuning
    chosen = failures_tuning.get_config().variants["rlff-own-pot-gp"].to_dict()
    self.assertEqual(registry.flatten(registry.VARIANTS["rlff-plus"]),
                     registry.flatten(chosen))

  def test_rlff_relative_is_the_tuning_candidate_it_was_chosen_as(self):
    """With the settings its tuning and its test ran every arm with (the entropy bonus)."""
    from configs.sweeps import relative_heldout, relative_tuning
    chosen = relative_tuning.relative(*relative_tuning.CANDIDATES[relative_tuning.CHOSEN])
    shared = dict(s.split("=") for s in relative_heldout.get_config().settings)
    self.assertEqual(shared, dict(s.split("=") for s in relative_tuning.get_config().settings))
    variant = registry.flatten(registry.VARIANTS["rlff-relative"])
    self.assertEqual({k: str(variant.pop(k)) for k in shared}, shared)
    self.assertEqual(variant, registry.flatten(chosen))


  def test_each_chosen_episodic_variant_is_its_tuning_candidate(self):
    """With the settings its tuning ran every arm with (the entropy bonus), not the setting."""
    from configs.sweeps import episodic_tuning
    shared = dict(s.split("=") for s in episodic_tuning.get_config().settings)
    for method, name in episodic_tuning.CHOSEN.items():
      variant = registry.flatten(registry.VARIANTS[name])
      self.assertEqual({k: str(variant.pop(k)) for k in shared}, shared, name)
      self.assertEqual(variant, registry.flatten(episodic_tuning.CANDIDATES[method][name]), name)


if __name__ == "__main__":
  absltest.main()
