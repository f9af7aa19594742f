"""Config strings and validation: every config is checked once, before any work starts.

`configs/<domain>.py:key=value,key=value` sets the common knobs; `--config.a.b=...` sets any
field. Both end in `validate`, whose errors are one line naming the value and what is allowed.
"""

import ml_collections

from rlff.errors import UserError

METHODS = ("rlff", "ppo", "pofd", "gail")
SHORT_KEYS = {"alpha": int, "method": str, "seed": int, "task": str, "steps": int,
              "sparse_mode": str}


def _parse_int(key: str, text: str) -> int:
  try:
    value = float(text.replace("_", "")) if any(c in text for c in ".eE") else int(text.replace("_", ""))
  except ValueError:
    raise UserError(f"config {key}={text!r}: expected an integer") from None
  if value != int(value):
    raise UserError(f"config {key}={text!r}: expected an integer")
  return int(value)


def apply_config_string(config: ml_collections.ConfigDict, domain: str,
                        arg: str | None) -> ml_collections.ConfigDict:
  """Applies 'alpha=15,method=ppo,...' to `config`. `task` may be 'walk' or 'walker-walk'."""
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
    config[key] = _parse_int(key, text) if SHORT_KEYS[key] is int else text
  return config


def validate(config: ml_collections.ConfigDict) -> ml_collections.ConfigDict:
  """Raises UserError (one line) on the first invalid value; returns the config."""
  from rlff.envs.sparse import MODES  # pylint: disable=g-import-not-at-top
  from rlff.envs.suite import parse_task  # pylint: disable=g-import-not-at-top
  from rlff.runtime import KINDS  # pylint: disable=g-import-not-at-top

  def check(ok: bool, message: str):
    if not ok:
      raise UserError(message)

  def is_int(x):
    return isinstance(x, int) and not isinstance(x, bool)

  parse_task(config.task)
  check(is_int(config.alpha) and config.alpha >= 1,
        f"alpha must be an integer >= 1, got {config.alpha!r}")
  check(config.sparse_mode in MODES,
        f"sparse_mode must be one of {', '.join(MODES)}, got {config.sparse_mode!r}")
  check(config.method in METHODS,
        f"unknown method {config.method!r}; expected one of {', '.join(METHODS)}")
  check(is_int(config.seed) and config.seed >= 0,
        f"seed must be a non-negative integer, got {config.seed!r}")
  check(is_int(config.steps) and config.steps > 0,
        f"steps must be a positive integer, got {config.steps!r}")

  p = config.ppo
  for name in ("num_envs", "unroll_length", "epochs", "num_minibatches"):
    check(is_int(p[name]) and p[name] >= 1, f"ppo.{name} must be an integer >= 1, got {p[name]!r}")
  check(p.num_envs * p.unroll_length >= p.num_minibatches,
        f"ppo.num_minibatches={p.num_minibatches} is larger than the batch "
        f"(num_envs x unroll_length = {p.num_envs * p.unroll_length})")
  check(p.learning_rate > 0, f"ppo.learning_rate must be > 0, got {p.learning_rate!r}")
  check(0 < p.gamma <= 1, f"ppo.gamma must be in (0, 1], got {p.gamma!r}")
  check(0 <= p.gae_lambda <= 1, f"ppo.gae_lambda must be in [0, 1], got {p.gae_lambda!r}")
  check(p.clip_eps > 0, f"ppo.clip_eps must be > 0, got {p.clip_eps!r}")
  check(p.max_grad_norm > 0, f"ppo.max_grad_norm must be > 0, got {p.max_grad_norm!r}")
  check(p.entropy_coef is None or p.entropy_coef >= 0,
        f"ppo.entropy_coef must be >= 0 (or unset: the method's own), got {p.entropy_coef!r}")
  check(p.value_coef >= 0, f"ppo.value_coef must be >= 0, got {p.value_coef!r}")

  from rlff.networks import ACTIVATIONS  # pylint: disable=g-import-not-at-top
  n = config.network
  check(n.activation in ACTIVATIONS,
        f"network.activation must be one of {', '.join(ACTIVATIONS)}, got {n.activation!r}")
  for name in ("policy_hidden", "value_hidden"):
    check(len(n[name]) >= 1 and all(is_int(h) and h > 0 for h in n[name]),
          f"network.{name} must be a non-empty tuple of positive integers, got {n[name]!r}")

  r = config.runtime
  check(r.kind in KINDS, f"runtime.kind must be one of {', '.join(KINDS)}, got {r.kind!r}")
  check(is_int(r.num_actors) and 1 <= r.num_actors <= p.num_envs,
        f"runtime.num_actors must be an integer in [1, ppo.num_envs={p.num_envs}], "
        f"got {r.num_actors!r}")
  check(is_int(r.learner_threads) and r.learner_threads >= 1,
        f"runtime.learner_threads must be an integer >= 1, got {r.learner_threads!r}")
  check(is_int(r.max_restarts) and r.max_restarts >= 0,
        f"runtime.max_restarts must be an integer >= 0, got {r.max_restarts!r}")

  from rlff.reference import GENERATORS  # pylint: disable=g-import-not-at-top
  f = config.failures
  check(f.generator in GENERATORS,
        f"failures.generator must be one of {', '.join(GENERATORS)}, got {f.generator!r} "
        "(make other kinds with launch/make_failures.py and set failures.path)")
  check(is_int(f.seed) and f.seed >= 0, f"failures.seed must be a non-negative integer, got {f.seed!r}")
  check(f.margin >= 0, f"failures.margin must be >= 0 (0 = keep all), got {f.margin!r}")

  sh = config.shaping
  check(sh.lambda1 >= 0, f"shaping.lambda1 must be >= 0, got {sh.lambda1!r}")
  check(sh.env_reward_coef >= 0, f"shaping.env_reward_coef must be >= 0, got {sh.env_reward_coef!r}")
  d = config.discriminator
  check(d.activation in ACTIVATIONS,
        f"discriminator.activation must be one of {', '.join(ACTIVATIONS)}, got {d.activation!r}")
  check(len(d.hidden) >= 1 and all(is_int(h) and h > 0 for h in d.hidden),
        f"discriminator.hidden must be a non-empty tuple of positive integers, got {d.hidden!r}")
  check(d.learning_rate > 0, f"discriminator.learning_rate must be > 0, got {d.learning_rate!r}")
  check(is_int(d.epochs) and d.epochs >= 1, f"discriminator.epochs must be an integer >= 1, got {d.epochs!r}")
  check(is_int(d.batch_size) and d.batch_size >= 2,
        f"discriminator.batch_size must be an integer >= 2, got {d.batch_size!r}")
  check(d.gradient_penalty >= 0,
        f"discriminator.gradient_penalty must be >= 0, got {d.gradient_penalty!r}")

  e = config.eval
  check(is_int(e.every_steps) and e.every_steps >= 0,
        f"eval.every_steps must be an integer >= 0 (0 = only at the end), got {e.every_steps!r}")
  check(is_int(e.episodes) and e.episodes >= 1,
        f"eval.episodes must be an integer >= 1, got {e.episodes!r}")
  check(is_int(config.checkpoint.every_steps) and config.checkpoint.every_steps >= 0,
        f"checkpoint.every_steps must be an integer >= 0, got {config.checkpoint.every_steps!r}")
  check(is_int(config.checkpoint.keep) and config.checkpoint.keep >= 1,
        f"checkpoint.keep must be an integer >= 1, got {config.checkpoint.keep!r}")
  return config


def resolve(config: ml_collections.ConfigDict) -> ml_collections.ConfigDict:
  """A copy with every method-dependent default filled in (what a run records and uses).
  Done after all overrides, so `--config.method=...` picks its own defaults too."""
  from rlff.shaping import METHODS as METHOD_TABLE  # pylint: disable=g-import-not-at-top
  config = ml_collections.ConfigDict(config.to_dict())
  if config.ppo.entropy_coef is None:
    config.ppo.entropy_coef = METHOD_TABLE[config.method].entropy_coef
  return validate(config)
