"""A config field declared once: its default, what it does, what values it takes, and what a
stored config that predates it reads as.

A group of fields (`config.shaping`, `config.failures`, ...) is a dict name -> Field. The base
config's group (`group`), its validation (`check_group`), the values an older run's config.json
lacks (`before_values`) and the keyword arguments its consumer is built with (`values_of`) are
all read from that one dict, so a new knob is one entry and nothing else.
"""

import dataclasses
import math
from typing import Any

import ml_collections
from ml_collections import config_dict

_SAME = object()  # Field.before's default: the field's own default.


@dataclasses.dataclass(frozen=True)
class Field:
  """`default` sets its kind: a bool is true or false, a tuple is a tuple of positive integers
  (layer sizes), a str is free text unless `choices` lists what it may be, an int with
  `integer` is a whole number, anything else a finite number. `low`/`high` bound a number
  (inclusive, or exclusive where `low_open`/`high_open`); no bound = any finite number, a
  cost as well as a weight. `unset`: the type of a field whose default is None, "unset: the
  method's or the machine's" (filled in by rlff.training.config.resolve). `hint` follows the
  allowed values in an error ("(0 = measured)"). `before`: the value a stored config that
  lacks the field reads as, the one that reproduces what such a run did (its default unless
  said)."""
  default: Any
  doc: str
  choices: tuple = ()
  low: float | None = None
  high: float | None = None
  low_open: bool = False
  high_open: bool = False
  integer: bool = False
  unset: type | None = None
  hint: str = ""
  before: Any = _SAME

  @property
  def value_before(self):
    return self.default if self.before is _SAME else self.before

  def problem(self, name: str, value) -> str | None:
    """Why `value` is not allowed for this field, named `name`, as one line; None if it is."""
    if value is None and self.unset is not None:
      return None
    allowed = self._refused(value)
    if allowed is None:
      return None
    extra = f" {self.hint}" if self.hint else ""
    extra += " (or unset: the method's or the machine's)" if self.unset is not None else ""
    return f"{name} must be {allowed}{extra}, got {value!r}"

  def _refused(self, value) -> str | None:
    """What the field allows, where `value` is not among it; None where it is."""
    kind = self.unset if self.unset is not None else type(self.default)
    if self.choices:  # True == 1: a flag is not a choice among numbers.
      ok = value in self.choices and isinstance(value, bool) == (kind is bool)
      return None if ok else f"one of {', '.join(map(str, self.choices))}"
    if kind is bool:
      return None if isinstance(value, bool) else "true or false"
    if kind is tuple:
      ok = (isinstance(value, (tuple, list)) and len(value) >= 1
            and all(_is_int(h) and h > 0 for h in value))
      return None if ok else "a non-empty tuple of positive integers"
    if kind is str:
      return None if isinstance(value, str) else "a string"
    integer = self.integer or kind is int and self.unset is not None
    is_number = _is_int(value) if integer else (
        isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value))
    inside = is_number and (
        (self.low is None or (value > self.low if self.low_open else value >= self.low)) and
        (self.high is None or (value < self.high if self.high_open else value <= self.high)))
    return None if inside else self._bounds("an integer" if integer else "a finite number",
                                            integer)

  def _bounds(self, kind: str, integer: bool) -> str:
    if self.low is not None and self.high is not None:
      return (f"{'an integer ' if integer else ''}in {'(' if self.low_open else '['}{self.low}, "
              f"{self.high}{')' if self.high_open else ']'}")
    if self.low is not None:
      return f"{'an integer ' if integer else ''}{'>' if self.low_open else '>='} {self.low}"
    if self.high is not None:
      return f"{'an integer ' if integer else ''}{'<' if self.high_open else '<='} {self.high}"
    return kind


def _is_int(x) -> bool:
  return isinstance(x, int) and not isinstance(x, bool)


def group(fields: dict[str, Field]) -> ml_collections.ConfigDict:
  """The base config's group: every field at its default (an `unset` one as a placeholder of
  its type, so that the shell's --config.group.name=... parses to that type)."""
  return ml_collections.ConfigDict({
      name: config_dict.placeholder(field.unset) if field.unset is not None else field.default
      for name, field in fields.items()})


def check_group(prefix: str, fields: dict[str, Field], values) -> str | None:
  """The first field of `values` (a config group) that its Field refuses, as one line."""
  for name, field in fields.items():
    problem = field.problem(f"{prefix}.{name}", values[name])
    if problem:
      return problem
  return None


def before_values(prefix: str, fields: dict[str, Field]) -> dict:
  """{"prefix.name": what a stored config that lacks the field reads as}."""
  return {f"{prefix}.{name}": field.value_before for name, field in fields.items()}


def values_of(values, fields: dict[str, Field]) -> dict:
  """The group's values of `fields`, by name: the keyword arguments of what reads them."""
  return {name: values[name] for name in fields}
