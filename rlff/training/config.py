"""Config strings and validation: every config is checked once, before any work starts.

`configs/<domain>.py:key=value,key=value` sets the common knobs; `--config.a.b=...` sets any
field. Both end in `validate`, whose errors are one line naming the value and what is allowed.
Method names and defaults come from rlff/methods/registry.py; every group's fields are
checked by their own declarations (rlff.fields.Field, gathered in rlff/training/fields.py's
GROUPS), and only what ties fields together is checked here.
"""

import ml_collections

from rlff.errors import UserError
from rlff.training import layout

SHORT_KEYS = {"alpha": int, "method": str, "seed": int, "task": str, "steps": int,
              "sparse_mode": str}


def _parse_int(key: str, text: str) -> int:
  try:
    digits = text.replace("_", "")
    value = float(digits) if any(c in text for c in ".eE") else int(digits)
  except ValueError:
    raise UserError(f"config {key}={text!r}: expected an integer") from None
  if value != int(value):
    raise UserError(f"config {key}={text!r}: expected an integer")
  return int(value)


def apply_config_string(config: ml_collections.ConfigDict, domain: str,
                        arg: str | None) -> ml_collections.ConfigDict:
  """Applies 'alpha=15,method=ppo,...' to `config`, left to right. `task` may be 'walk' or
  'walker-walk'; `method` may be a registered variant (rlff.methods.registry.VARIANTS), which
  sets its method and its own fields."""
  from rlff.methods import registry
  if not arg:
    return config
  for item in arg.split(","):
    key, sep, text = item.partition("=")
    key, text = key.strip(), text.strip()
    if not sep or not key:
      raise UserError(f"config string item {item!r}: expected key=value "
                      f"(keys: {', '.join(SHORT_KEYS)})")
    if key not in SHORT_KEYS:
      raise UserError(f"unknown config key {key!r}; allowed keys: {', '.join(SHORT_KEYS)} "
                      "(set any other field with --config.<field>=...)")
    if key == "task" and "-" not in text:
      text = f"{domain}-{text}"
    if key == "method" and text in registry.VARIANTS:  # Its settings, which later items may change.
      config.update_from_flattened_dict(registry.variant_fields(text))
      config.variant = text
      continue
    if key == "method":
      config.variant = ""
    config[key] = _parse_int(key, text) if SHORT_KEYS[key] is int else text
  return config


def _check(ok: bool, message: str) -> None:
  if not ok:
    raise UserError(message)


def _is_int(x) -> bool:
  return isinstance(x, int) and not isinstance(x, bool)


def _check_top(config) -> None:
  from rlff.envs.sparse import check_sparsity
  from rlff.envs import check_task
  from rlff.methods.registry import METHODS, VARIANTS
  check_task(config.task)
  _check(isinstance(config.gym.terminate_when_unhealthy, bool),
         f"gym.terminate_when_unhealthy must be true or false, got "
         f"{config.gym.terminate_when_unhealthy!r}")
  check_sparsity(config.alpha, config.sparse_mode)
  _check(config.method not in VARIANTS,
         f"method {config.method!r} is a variant (settings of its own): give it in the config "
         f"string, configs/<domain>.py:method={config.method}")
  _check(config.method in METHODS,
         f"unknown method {config.method!r}; expected one of {', '.join(METHODS)}")
  _check(config.variant == "" or config.variant in VARIANTS and
         VARIANTS[config.variant]["method"] == config.method,
         f"variant {config.variant!r} is not a registered variant of method {config.method!r} "
         "(set it with the config string's method=<variant>)")
  _check(_is_int(config.seed) and config.seed >= 0,
         f"seed must be a non-negative integer, got {config.seed!r}")
  _check(_is_int(config.steps) and config.steps > 0,
         f"steps must be a positive integer, got {config.steps!r}")


def _check_declared(config) -> None:
  """Every field of every declared group, by its own declaration (rlff.fields.Field)."""
  from rlff import fields
  from rlff.training.fields import GROUPS
  for prefix, declared in GROUPS.items():
    problem = fields.check_group(prefix, declared, config[prefix])
    _check(problem is None, problem)


def _check_ppo(p) -> None:
  batch = p.num_envs * p.unroll_length
  _check(batch % p.num_minibatches == 0,
         f"ppo.num_minibatches={p.num_minibatches} does not divide the batch (num_envs x "
         f"unroll_length = {batch}); every sample must be used: pick a divisor of {batch}")


def _check_runtime(config) -> None:
  r = config.runtime
  _check(r.num_actors is None or _is_int(r.num_actors) and 1 <= r.num_actors <= config.ppo.num_envs,
         f"runtime.num_actors must be an integer in [1, ppo.num_envs={config.ppo.num_envs}] "
         f"(or unset: runtime.layout's), got {r.num_actors!r}")
  _check(r.compiled_update is not True or layout.has_compiler(),
         "runtime.compiled_update=true needs a C++ compiler (g++, c++ or clang++) on PATH: "
         "torch.compile builds its kernels with it")


def _check_methods_data(config) -> None:
  """What ties the failure sources and the shaping fields to the method and to each other."""
  from rlff.methods.registry import METHODS
  f = config.failures
  against_failures = METHODS[config.method].reference == "failures"
  _check(not f.own_episodes or against_failures,
         f"failures.own_episodes is for methods trained against failures; {config.method} is not")
  _check(not f.relative or against_failures,
         f"failures.relative is for methods trained against failures; {config.method} is not")
  _check(not (f.relative and f.own_episodes),
         "failures.relative and failures.own_episodes are two rules for the run's own "
         "failures: set one")
  _check(config.shaping.failure_term != "potential" or config.discriminator.state_only,
         "shaping.failure_term=potential needs discriminator.state_only=true (its potential is "
         "lambda1 log D(s))")


def _check_eval_task(config) -> None:
  if config.eval.task:
    from rlff.envs import check_task
    check_task(config.eval.task)


def validate(config: ml_collections.ConfigDict) -> ml_collections.ConfigDict:
  """Raises UserError (one line) on the first invalid value; returns the config."""
  for check in (_check_top, _check_runtime, _check_declared, lambda c: _check_ppo(c.ppo),
                _check_methods_data, _check_eval_task):
    check(config)
  return config


def resolve(config: ml_collections.ConfigDict, recorded: dict | None = None,
            log_layout=None) -> ml_collections.ConfigDict:
  """A copy with every default that depends on the method or the machine filled in (what a run
  records and uses). Done after all overrides, so `--config.method=...` picks its own defaults
  too. `recorded`: the stored config of the run being resumed, whose layout it keeps;
  `log_layout(line)` hears how the layout was chosen."""
  from rlff.methods import registry
  config = ml_collections.ConfigDict(config.to_dict())
  for key, value in registry.defaults(config.method).items():
    group, name = key.split(".")
    if config[group][name] is None:
      config[group][name] = value
  validate(config)
  why = layout.choose(config, layout.cores(), (recorded or {}).get("runtime"))
  if log_layout is not None:
    log_layout(why)
  return validate(config)
