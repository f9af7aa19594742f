"""Deterministic evaluation on the dense reward: the paper's metric for every method.

The episodes run on the actors (`Runtime.evaluate`, each actor with environments of its own,
rlff.agent.actor.Actor.evaluate); what the run decides is which start states they have.
"""

EVAL_SEED_OFFSET = 1_000_003  # Evaluation episodes never share a seed with training envs.


def eval_seeds(seed: int, episodes: int) -> list[int]:
  """The evaluation episodes' seeds of run `seed`: the same start states at every evaluation."""
  return [EVAL_SEED_OFFSET + seed * 1000 + i for i in range(episodes)]
