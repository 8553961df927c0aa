"""The benchmark harness: sweep tasks, result store, executors, sweep driver and report."""
