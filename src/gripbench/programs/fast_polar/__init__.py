"""The fast polar LP.

Facet tables and a warm dual simplex, compiled kernels beside their numpy references.
"""
