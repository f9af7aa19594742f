"""Memoized named indexing for a dm_control Physics.

dm_control tasks read their observations and rewards through `physics.named.data.xpos['torso',
'z']`-style lookups, and dm_control converts the names to array indices again on every call. Where
it still counts: every environment stepped one by one — any suite task without a batched port
(rlff/envs/batched/), data collection, rendering — and every reset (`launch/bench.py
--env_only` measures a stack's steps). The names of a compiled model never change, so the
conversion can be done once per key. `memoize(physics)` swaps
the physics' named indexers for ones that remember each key's numeric index. Keys with lists of
names and slices in them (`xmat[1:, ['xx', 'xz']]`: walker's, hopper's, humanoid's observations) are
remembered under a frozen copy that records every item's type, so `1`, `True` and `1.0` never share
an entry; keys that cannot be frozen (arrays) take dm_control's path. Values read and written are
dm_control's own arrays: results are identical (tests/envs/test_named_index.py checks reads and
writes against dm_control's own indexing)."""

from dm_control.mujoco import index as _index

from rlff.envs import private


def _frozen(key):
  """A hashable stand-in for `key`, equal for two keys only if dm_control reads them alike:
  every item is tagged with its type, through tuples, lists and slices."""
  kind = type(key)
  if kind is str:
    return key
  if kind is tuple or kind is list:
    return (kind, tuple(_frozen(item) for item in key))
  if kind is slice:
    return (slice, _frozen(key.start), _frozen(key.stop), _frozen(key.step))
  hash(key)  # Unhashable (arrays): TypeError, dm_control's path.
  return (kind, key)


class _MemoFieldIndexer:
  """A FieldIndexer whose key conversions are computed once per key."""

  __slots__ = ("_inner", "_field", "_keys")

  def __init__(self, inner: _index.FieldIndexer):
    self._inner = inner
    self._field = private.indexer_field(inner)
    self._keys = {}

  def _convert_key(self, key):
    try:
      frozen = _frozen(key)
    except TypeError:
      return private.convert_key(self._inner, key)
    converted = self._keys.get(frozen)
    if converted is None:  # No key converts to None (dm_control rejects None indices).
      # Outside any except block, so an unknown name raises dm_control's own KeyError alone.
      converted = self._keys[frozen] = private.convert_key(self._inner, key)
    return converted

  def __getitem__(self, key):
    return self._field[self._convert_key(key)]

  def __setitem__(self, key, value):
    self._field[self._convert_key(key)] = value

  def __getattr__(self, name):
    return getattr(self._inner, name)

  def __repr__(self):
    return repr(self._inner)


def _memo_struct(struct_indexer):
  fields = {name: (_MemoFieldIndexer(indexer) if isinstance(indexer, _index.FieldIndexer)
                   else indexer)
            for name, indexer in struct_indexer._asdict().items()}  # A namedtuple's own API.
  return _index.make_struct_indexer(fields)


def memoize(physics) -> None:
  """Makes `physics.named` convert each key once. A physics that reloads its model builds new
  (plain) indexers, which stay correct, only slower."""
  named = physics.named
  private.set_named(physics, type(named)(model=_memo_struct(named.model),
                                         data=_memo_struct(named.data)))
