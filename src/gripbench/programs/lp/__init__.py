"""The linearized LPs on HiGHS.

The paper's polar LP (24) with its face recovery, and the primal LP.
"""
