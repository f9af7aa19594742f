"""Methods: each one's reward r', the discriminator, and the registry that declares them.

`relabeller.make_relabeller` builds what the learner is handed for a run; `registry.METHODS` is
the one place a method is declared. The package imports nothing itself, so what reads only the
registry (a sweep, plot.py) starts without torch.
"""
