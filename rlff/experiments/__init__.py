"""Experiments: a run from a config (build, train loop, checkpoints, metrics, evaluation, run
directories), and what turns many runs into results (sweeps and their backends, figures,
videos). The launch scripts are thin shells around this package."""
