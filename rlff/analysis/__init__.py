"""What turns finished runs into results: learning curves and tables, IQMs with bootstrap
intervals, comparisons between arms, and videos of a run's policy."""
