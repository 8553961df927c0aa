"""The exact SOCP of both soft-finger models, on a kept Clarabel solver or modelled in cvxpy."""
