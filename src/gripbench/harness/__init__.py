"""The benchmark harness: tasks, timing, the sweep driver, executors, the store and tables.

Sweep tasks and their timing, the sweep driver and its executors, the crash-safe result
store and the stored tables (with their LaTeX and plots). The report that reads the
tables is :mod:`gripbench.report`.
"""
