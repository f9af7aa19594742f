"""config.failures: every knob of every failure source, declared once (rlff.fields.Field).

The base config's `failures` group, its validation, what an older run's stored config reads as,
and the keyword arguments each source is built with all come from the dicts below: a new knob
of a source is one entry in its dict, read by name where the source is built
(rlff.training.build).
"""

from rlff.fields import Field

GENERATORS = ("random_actions", "random_policy")  # Derived at a run's start (reference.py).
LABELS = ("worst", "shuffled")                    # relative.py's rule and its control.
MIN_EPISODES = 4  # Fewer in relative.py's window: no labels yet, and the failure term is 0.

# A set loaded from a file or derived from the expert demonstrations (reference.py).
REFERENCE = {
    "path": Field("", "Failed experiences (.npz); \"\" = derive them with `generator`."),
    "generator": Field("random_actions", "random_actions (the paper's: the expert demos' "
                       "states, uniform random actions) or random_policy (as many episodes "
                       "as the demos); other kinds: launch/make_failures.py and `path`.",
                       choices=GENERATORS),
    "seed": Field(0, "Seeds the derived failures.", low=0, integer=True),
    "margin": Field(0.0, "> 0: keep failure episodes below margin x the expert mean return "
                    "(0 = keep all).", low=0),
}

# The run's own failed episodes replace the set's pairs, first in first out (own_episodes.py).
OWN_EPISODES = {
    "own_episodes": Field(False, "True: the run's own failed episodes (fell, or returned below "
                          "own_margin x the expert set's mean) replace the set's pairs."),
    "own_margin": Field(0.5, "Where an own episode counts as failed (ignored for falls).",
                        low=0),
}

# Failures relative to the run, no reference set (relative.py): keyword arguments of
# RelativeFailures, by name.
RELATIVE = {
    "worst_share": Field(0.2, "q: the share of the window's episodes labelled failed.",
                         low=0, high=1, low_open=True, high_open=True),
    "fall_steps": Field(50, "N: the steps before a fall labelled failed (0 = none).", low=0,
                        integer=True),
    "window": Field(64, "Recent episodes the labels are drawn from.", low=MIN_EPISODES,
                    integer=True),
    "labels": Field("worst", "worst | shuffled (the control: as many episodes and fall tails, "
                    "picked at random from the window).", choices=LABELS),
    "other_class": Field("rest", "D's other class (label 1): the rest of the window's samples, "
                         "or best: the steps of its best `worst_share` episodes by return, so "
                         "that D contrasts the run's successes with its failures.",
                         choices=("rest", "best")),
}

FAILURES = {
    **REFERENCE, **OWN_EPISODES,
    "relative": Field(False, "True: failures relative to the run: among its last `window` "
                      "episodes the worst `worst_share` by return and the `fall_steps` steps "
                      "before each fall; D trains on the rest of those samples against them."),
    **RELATIVE,
}
