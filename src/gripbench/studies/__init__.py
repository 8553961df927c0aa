"""Studies of the report: each one module, its config and a run that returns tables."""
