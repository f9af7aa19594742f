"""A run's life: its config validated and resolved, its parts built, the train loop, checkpoints
and exact resume, the evaluation schedule, metrics, run directories, the machine's layout and
the command line's one-line errors. The launch scripts are thin shells around it."""
