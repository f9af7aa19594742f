"""Config strings and validation: every config is checked once, before any work starts.

`configs/<domain>.py:key=value,key=value` sets the common knobs; `--config.a.b=...` sets any
field. Both end in `validate`, whose errors are one line naming the value and what is allowed.
Method names, method defaults and `config.shaping` come from rlff/methods/registry.py.
"""

import math

import ml_collections

from rlff.errors import UserError
from rlff.experiments import layout

# Fields added after runs were made, with the value that reproduces what those runs did: a run's
# stored config.json that lacks one reads as holding that value (resume, loading its agent).
# config.shaping's fields are not listed: each reads as its declared default (added_fields).
_ADDED_OUTSIDE_SHAPING = {
    "network.state_dependent_std": False, "network.normalize_observations": True,
    "runtime.policy_lag": 0, "runtime.actor_timeout_s": 0.0, "runtime.layout": "fixed",
    "discriminator.label_smoothing": 0.0, "discriminator.state_only": False,
    "failures.own_episodes": False, "failures.own_margin": 0.5,
    "runtime.compiled_update": False, "eval.task": "", "failures.relative": False,
    "failures.worst_share": 0.2, "failures.fall_steps": 50, "failures.window": 64,
    "failures.labels": "worst"}


def added_fields() -> dict:
  """Every field a stored config may lack, with the value it then reads as: the fields above,
  and each config.shaping field at the default the method registry declares for it (a method's
  field leaves every other method as it was)."""
  from rlff.methods.registry import SHAPING
  return {**_ADDED_OUTSIDE_SHAPING,
          **{f"shaping.{name}": spec[0] for name, spec in SHAPING.items()}}
# Fields rlff no longer has, with the value a stored config may hold for them and still be
# the same run today (the written-out update, ppo.backend=numpy, and its helper process went
# on 2026-12-16: a run made with it resumes only with --restart).
REMOVED_FIELDS = {"ppo.backend": "torch", "runtime.learner_processes": None}


def with_added_fields(stored: dict) -> dict:
  """A stored config (nested dicts from config.json) as today's fields read it: every missing
  added_fields() entry added, every REMOVED_FIELDS entry that holds its harmless value (None:
  any value) dropped; another value stays, so a resume names it as a difference."""
  def parent(path: str) -> tuple[dict, str]:
    *groups, name = path.split(".")
    node = stored
    for group in groups:
      node = node.setdefault(group, {})
    return node, name
  for path, value in added_fields().items():
    node, name = parent(path)
    node.setdefault(name, value)
  for path, value in REMOVED_FIELDS.items():
    node, name = parent(path)
    if name in node and (value is None or node[name] == value):
      del node[name]
  return stored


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
      continue
    config[key] = _parse_int(key, text) if SHORT_KEYS[key] is int else text
  return config


def _check(ok: bool, message: str) -> None:
  if not ok:
    raise UserError(message)


def _is_int(x) -> bool:
  return isinstance(x, int) and not isinstance(x, bool)


def _check_int(value, name: str, low: int, what: str = "") -> None:
  _check(_is_int(value) and value >= low,
         f"{name} must be an integer >= {low}{what}, got {value!r}")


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
  _check(_is_int(config.seed) and config.seed >= 0,
         f"seed must be a non-negative integer, got {config.seed!r}")
  _check(_is_int(config.steps) and config.steps > 0,
         f"steps must be a positive integer, got {config.steps!r}")


def _check_ppo(p) -> None:
  for name in ("num_envs", "unroll_length", "epochs", "num_minibatches"):
    _check_int(p[name], f"ppo.{name}", 1)
  batch = p.num_envs * p.unroll_length
  _check(batch % p.num_minibatches == 0,
         f"ppo.num_minibatches={p.num_minibatches} does not divide the batch (num_envs x "
         f"unroll_length = {batch}); every sample must be used: pick a divisor of {batch}")
  _check(p.learning_rate > 0, f"ppo.learning_rate must be > 0, got {p.learning_rate!r}")
  _check(0 < p.gamma <= 1, f"ppo.gamma must be in (0, 1], got {p.gamma!r}")
  _check(0 <= p.gae_lambda <= 1, f"ppo.gae_lambda must be in [0, 1], got {p.gae_lambda!r}")
  _check(p.clip_eps > 0, f"ppo.clip_eps must be > 0, got {p.clip_eps!r}")
  _check(p.max_grad_norm > 0, f"ppo.max_grad_norm must be > 0, got {p.max_grad_norm!r}")
  _check(p.entropy_coef is None or p.entropy_coef >= 0,
         f"ppo.entropy_coef must be >= 0 (or unset: the method's own), got {p.entropy_coef!r}")
  _check(p.value_coef >= 0, f"ppo.value_coef must be >= 0, got {p.value_coef!r}")


def _check_layers(value, name: str) -> None:
  _check(len(value) >= 1 and all(_is_int(h) and h > 0 for h in value),
         f"{name} must be a non-empty tuple of positive integers, got {value!r}")


def _check_networks(config) -> None:
  from rlff.agent.networks import ACTIVATIONS
  for group in ("network", "discriminator"):
    activation = config[group].activation
    _check(activation in ACTIVATIONS, f"{group}.activation must be one of "
           f"{', '.join(ACTIVATIONS)}, got {activation!r}")
  _check_layers(config.network.policy_hidden, "network.policy_hidden")
  _check_layers(config.network.value_hidden, "network.value_hidden")
  d = config.discriminator
  _check_layers(d.hidden, "discriminator.hidden")
  _check(d.learning_rate > 0, f"discriminator.learning_rate must be > 0, got {d.learning_rate!r}")
  _check_int(d.epochs, "discriminator.epochs", 1)
  _check_int(d.batch_size, "discriminator.batch_size", 2)
  _check(d.gradient_penalty >= 0,
         f"discriminator.gradient_penalty must be >= 0, got {d.gradient_penalty!r}")
  _check(isinstance(d.label_smoothing, (int, float)) and 0 <= d.label_smoothing < 0.5,
         f"discriminator.label_smoothing must be in [0, 0.5), got {d.label_smoothing!r}")
  _check(isinstance(d.state_only, bool),
         f"discriminator.state_only must be true or false, got {d.state_only!r}")


def _check_runtime(config) -> None:
  from rlff.runtime import KINDS
  r = config.runtime
  _check(r.layout in layout.LAYOUTS, f"runtime.layout must be one of {', '.join(layout.LAYOUTS)}, "
         f"got {r.layout!r}")
  _check(r.kind is None or r.kind in KINDS,
         f"runtime.kind must be one of {', '.join(KINDS)} (or unset: runtime.layout's), "
         f"got {r.kind!r}")
  _check(r.num_actors is None or _is_int(r.num_actors) and 1 <= r.num_actors <= config.ppo.num_envs,
         f"runtime.num_actors must be an integer in [1, ppo.num_envs={config.ppo.num_envs}] "
         f"(or unset: runtime.layout's), got {r.num_actors!r}")
  if r.learner_threads is not None:
    _check_int(r.learner_threads, "runtime.learner_threads", 1, " (or unset: runtime.layout's)")
  _check(r.compiled_update in (None, True, False),
         f"runtime.compiled_update must be true or false (or unset: runtime.layout's), got "
         f"{r.compiled_update!r}")
  _check(not r.compiled_update or layout.has_compiler(),
         "runtime.compiled_update=true needs a C++ compiler (g++, c++ or clang++) on PATH: "
         "torch.compile builds its kernels with it")
  _check_int(r.max_restarts, "runtime.max_restarts", 0)
  _check(isinstance(r.actor_timeout_s, (int, float)) and not isinstance(r.actor_timeout_s, bool)
         and r.actor_timeout_s >= 0,
         f"runtime.actor_timeout_s must be >= 0 (0 = measured), got {r.actor_timeout_s!r}")
  _check(_is_int(r.policy_lag) and r.policy_lag in (0, 1),
         f"runtime.policy_lag must be 0 (synchronous) or 1 (collect during the update), "
         f"got {r.policy_lag!r}")


# A constant per step may be a cost: the bonus control matches a shaping term whose mean is
# negative on some tasks (configs/sweeps/failures_test.py).
_SIGNED_SHAPING = ("bonus",)


def _check_data_and_shaping(config) -> None:
  from rlff.data.reference import GENERATORS
  from rlff.methods.registry import METHODS, SHAPING
  f = config.failures
  _check(f.generator in GENERATORS,
         f"failures.generator must be one of {', '.join(GENERATORS)}, got {f.generator!r} "
         "(make other kinds with launch/make_failures.py and set failures.path)")
  _check_int(f.seed, "failures.seed", 0)
  _check(f.margin >= 0, f"failures.margin must be >= 0 (0 = keep all), got {f.margin!r}")
  _check(isinstance(f.own_episodes, bool),
         f"failures.own_episodes must be true or false, got {f.own_episodes!r}")
  _check(f.own_margin >= 0, f"failures.own_margin must be >= 0, got {f.own_margin!r}")
  _check(not f.own_episodes or METHODS[config.method].reference == "failures",
         f"failures.own_episodes is for methods trained against failures; {config.method} is not")
  _check_relative_failures(config)
  _check(config.shaping.failure_term != "potential" or config.discriminator.state_only,
         "shaping.failure_term=potential needs discriminator.state_only=true (its potential is "
         "lambda1 log D(s))")
  for name, (default, _, *choices) in SHAPING.items():
    value = config.shaping[name]
    if choices:
      _check(value in choices[0], f"shaping.{name} must be one of {', '.join(choices[0])}, "
             f"got {value!r}")
    elif isinstance(default, bool):
      _check(isinstance(value, bool), f"shaping.{name} must be true or false, got {value!r}")
    elif name in _SIGNED_SHAPING:
      _check(math.isfinite(value), f"shaping.{name} must be a finite number, got {value!r}")
    else:
      _check(value >= 0, f"shaping.{name} must be >= 0, got {value!r}")


def _check_relative_failures(config) -> None:
  from rlff.methods.registry import METHODS
  from rlff.methods.relative_failures import LABELS, MIN_EPISODES
  f = config.failures
  _check(isinstance(f.relative, bool),
         f"failures.relative must be true or false, got {f.relative!r}")
  _check(isinstance(f.worst_share, (int, float)) and 0 < f.worst_share < 1,
         f"failures.worst_share must be in (0, 1), got {f.worst_share!r}")
  _check_int(f.fall_steps, "failures.fall_steps", 0, " (0 = none)")
  _check_int(f.window, "failures.window", MIN_EPISODES, " episodes")
  _check(f.labels in LABELS, f"failures.labels must be one of {', '.join(LABELS)}, got "
         f"{f.labels!r}")
  _check(not f.relative or METHODS[config.method].reference == "failures",
         f"failures.relative is for methods trained against failures; {config.method} is not")
  _check(not (f.relative and f.own_episodes),
         "failures.relative and failures.own_episodes are two rules for the run's own "
         "failures: set one")


def _check_schedule(config) -> None:
  _check_int(config.eval.every_steps, "eval.every_steps", 0, " (0 = only at the end)")
  _check_int(config.eval.early_every_steps, "eval.early_every_steps", 0,
             " (0 = every eval.every_steps throughout)")
  _check_int(config.eval.episodes, "eval.episodes", 1)
  _check_int(config.eval.final_evaluations, "eval.final_evaluations", 1)
  if config.eval.task:
    from rlff.envs import check_task
    check_task(config.eval.task)
  _check_int(config.checkpoint.every_steps, "checkpoint.every_steps", 0)
  _check_int(config.checkpoint.keep, "checkpoint.keep", 1)


def validate(config: ml_collections.ConfigDict) -> ml_collections.ConfigDict:
  """Raises UserError (one line) on the first invalid value; returns the config."""
  for check in (_check_top, lambda c: _check_ppo(c.ppo), _check_networks, _check_runtime,
                _check_data_and_shaping, _check_schedule):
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
