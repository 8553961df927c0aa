"""The exact SOCP for many wrenches at once.

Gripbench's own interior-point method (numpy and numba).
"""
