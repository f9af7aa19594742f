r"""The test of failures against the field's methods for episodic reward, on seeds 80-89, which
nothing was chosen on. Its arms, measure and goal, stated before its first run: RESULTS, "Do
failures help?", "Failures against the field's methods: the plan" (whole in
docs/results-archive.md). What it found: the same section, "The test against the field's methods
(seeds 80-89)".

  python launch/sweep.py --sweep=configs/sweeps/episodic_heldout.py --root=runs/episodic_test \
      --parallel=2 --actors_per_run=1

The benchmark is the five `end` settings (accumulate at alpha 1000) of the tuning; every arm at
entropy 0.01, as in the tuning. Arms, each name ending in -end but dense PPO's:

  ppo-dense                 the ceiling
  ppo-end                   sparse PPO
  rlff-relative-end         failures relative to the run, as registered
  <chosen>-end              sil, self-imitation, ircr and rrd, each as its tuning chose
                            (episodic_tuning.CHOSEN, registered variants of the same names)
  <contrast chosen>-end     the new arm: the run's best episodes against its worst

The tables the measure reads (share of the gap, P(arm > sparse PPO), P(contrast > each
method)), then forward progress on the falling tasks:

  python launch/plot.py --runs=runs/episodic_test --group_by=arm \
      --out=results --name=episodic_test --gaps="$(python -c '
  from configs.sweeps.episodic_heldout import gaps; print(gaps())')" --compare="$(python -c '
  from configs.sweeps.episodic_heldout import compares; print(compares())')" \
      --diagnostics=train/episode_forward,disc/heldout_accuracy_policy,disc/heldout_accuracy_reference
  python launch/plot.py ... --tasks=Walker2d-v5,Hopper-v5 --metric=eval/episode_forward \
      --name=episodic_test_forward
"""

from configs.sweeps import default
from configs.sweeps import episodic_tuning as tuning
from configs.sweeps import sparsity_pilot

SEEDS = tuple(range(80, 90))
FIELD = ("sil", "self-imitation", "ircr", "rrd")


def arms() -> dict[str, dict]:
  """Arm name -> its sweep variant (ppo-dense is the registry's own). Refuses until every
  tuning has chosen: a test with an arm missing would not be the test its plan states."""
  missing = [m for m in (*FIELD, "contrast") if m not in tuning.CHOSEN]
  if missing:
    raise ValueError(f"the tuning has not chosen for {', '.join(missing)} yet "
                     "(configs/sweeps/episodic_tuning.py CHOSEN)")
  return {"ppo-dense": {},
          "ppo-end": sparsity_pilot.get_config().variants["ppo-end"].to_dict(),
          **{_name(m): {"method": tuning.CHOSEN.get(m, m), **tuning.END}
             for m in ("rlff-relative", *FIELD, "contrast")}}


def _name(method: str) -> str:
  return f"{tuning.CHOSEN.get(method, method)}-end"


def _shaping() -> list[str]:
  """The arms that are not PPO: the ones the measure compares."""
  return [arm for arm in arms() if arm not in ("ppo-dense", "ppo-end")]


def gaps() -> str:
  """plot.py's --gaps: every shaping arm's share of sparse PPO's gap to dense PPO."""
  return ",".join(f"{arm}={arm}:ppo-end:ppo-dense" for arm in _shaping())


def compares() -> str:
  """plot.py's --compare: each shaping arm against sparse PPO, the new arm against each method."""
  new = _name("contrast")
  return ",".join([f"{a}:ppo-end" for a in _shaping()]
                  + [f"{new}:{_name(m)}" for m in ("rlff-relative", *FIELD)])


def get_config():
  c = default.get_config()
  c.tasks = sparsity_pilot.TASKS
  c.seeds = SEEDS
  c.alphas = (1,)  # Each arm sets its own.
  c.settings = tuple(tuning.get_config().settings)
  every = arms()
  for arm, fields in every.items():
    if fields:
      c.variants[arm] = fields
  c.methods = tuple(every)
  return c
