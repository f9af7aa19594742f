"""Data: demonstration files, experts, failure generators, a run's reference sets, and the
expert demonstrations rlff ships (rlff/data/demos/<task>.npz)."""
