"""The norm2 QP over the linearized cones.

Qpsolvers, a kept OSQP model and a hot-started DAQP model.
"""
