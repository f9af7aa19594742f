"""The one save/restore protocol (Acme's `Saveable`): two methods, one name, for everything a
checkpoint holds — environments and their wrappers, batches, actors, the runtime's actors, the
learner, its return scaler, the method's discriminator and auxiliary critic.

`save()` returns the object's whole state as plain data (numbers, strings, lists, dicts, numpy
arrays or tensors: what rlff.training.checkpoint writes and reads with weights_only=True);
`restore(state)` puts the object back exactly, so a run resumed from a checkpoint continues as
if it had never stopped. Torch's own objects (modules, optimizers, generators) keep torch's
names (`state_dict`, `get_state`) inside the `save` of whatever owns them.
"""

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Saveable(Protocol):

  def save(self) -> Any:
    ...

  def restore(self, state: Any) -> None:
    ...
