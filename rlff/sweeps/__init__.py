"""Many runs from one grid (methods x seeds x alphas x tasks), resumable, run locally or on a
Ray cluster."""
