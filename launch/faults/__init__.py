"""The fault injection `launch/inject_faults.py` runs and `tests/test_fault_injection.py`
checks: `injector` finds a program's file operations and fails each in turn; `programs` holds
the programs (a run, its resume, collect_demos, make_failures, plot) and what "whole" means
for each."""
