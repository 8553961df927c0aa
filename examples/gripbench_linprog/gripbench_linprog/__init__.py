"""gripbench-linprog: the paper's polar LP on scipy.optimize.linprog as a gripbench plugin.

The backend module (``gripbench_linprog.backend``) is ``examples/linprog_backend.py``,
copied into the wheel at build time; gripbench imports it through the
``gripbench.backends`` entry point the first time it lists or looks up backends.
"""
