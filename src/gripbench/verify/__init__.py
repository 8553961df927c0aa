"""Verification of contact forces: what every returned solution must pass.

A solution is accepted only when

* its coefficients (where the formulation has them) are ``>= -tol`` relative to their sum,
* the equilibrium residual ``G f + w_ext`` is small relative to the wrench's own scale (its
  force, or its torque about the contacts' centroid over the grasp's length), plus the
  round-off the float64 sums of the given forces can explain (a few ulps of the sizes of
  the terms they add up); forces so large that this round-off alone exceeds the tolerance
  cannot be verified and fail (see ``docs/verification.md``),
* every contact force lies in its contact model's *exact* cone, within a tolerance relative
  to the total normal force (this includes ``f_n >= 0``).

The criteria are implemented once, compiled (:mod:`.kernel`, on the grasp packed by
:mod:`.layout`); :class:`Verifier` holds a grasp's packed data and calls it for one wrench
or many; :func:`verify_forces` and :func:`verify_batch` check any forces a caller has.
"""

from gripbench.verify.forces import verify_batch, verify_forces
from gripbench.verify.records import BatchVerification, Tolerances, Verification
from gripbench.verify.verifier import ROUND_OFF_ULPS, Verifier, compiled_kernel

__all__ = [
    "ROUND_OFF_ULPS",
    "BatchVerification",
    "Tolerances",
    "Verification",
    "Verifier",
    "compiled_kernel",
    "verify_batch",
    "verify_forces",
]
