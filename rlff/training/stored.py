"""What a run's stored config.json reads as today: the fields added since it was written take
the value that reproduces what that run did, and fields rlff no longer has are dropped where
they held what today's code does anyway (resume, loading a run's agent)."""


def added_fields() -> dict:
  """Every field a stored config may lack, with the value it then reads as: each declared
  field's `before` (rlff.fields.Field; its default unless the field changed what a run does,
  as runtime.layout did: an older run reads as `fixed`)."""
  from rlff import fields
  from rlff.training.fields import GROUPS, RUN
  return {**{name: field.value_before for name, field in RUN.items()},
          **{path: value for prefix, declared in GROUPS.items()
             for path, value in fields.before_values(prefix, declared).items()}}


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
