"""``gripbench warmup``: compile (or load) every numba kernel once, ahead of any solve.

numba compiles gripbench's kernels on their first use ever and caches the machine code with
the package (:mod:`.kernel_cache` says whether that cache is warm), so later processes only
load them. ``make venv`` runs this once after installing, so that no command, test or worker
process pays the compile. It sits above the backends it warms: they import
:mod:`.kernel_cache`, never this module.
"""

from __future__ import annotations

import time

import numpy as np

from gripbench.kernel_cache import cold_kernels, silence_notice

__all__ = ["compile_fast_polar_kernels", "compile_socp_batch_kernels", "warmup",
           "warmup_command"]


def compile_fast_polar_kernels() -> float:
    """Compile (or load) the fast polar LP's and the verification's kernels; return seconds.

    They compile on their first import ever (explicit signatures).
    """
    start = time.perf_counter()
    from gripbench.programs.fast_polar import (  # noqa: F401
        active_set_kernel,
        facet_kernel,
        simplex_kernel,
    )
    from gripbench.verify import kernel  # noqa: F401

    return time.perf_counter() - start


def compile_socp_batch_kernels() -> float:
    """Compile (or load) the exact batch SOCP's kernels, lanes and lane-free; return seconds.

    They compile on their first call: one ``solve_many`` and one ``solve`` per soft-finger
    model on the flask.
    """
    from gripbench.programs.socp_batch.backend import BatchSOCP
    from gripbench.scenarios import whirling_flask

    start = time.perf_counter()
    weight = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0])
    for model in ("linear", "elliptical"):
        problem = BatchSOCP(whirling_flask(model).grasp)
        problem.solve_many(weight.reshape(1, 6))
        problem.solve(weight)  # the lane-free kernel
    return time.perf_counter() - start


def warmup() -> dict[str, float]:
    """Compile (or load) every kernel; return the seconds each group took.

    ``fast_polar`` is the fast polar LP's and the verification's kernels, ``socp_batch``
    the exact batch SOCP's interior-point kernels (both run on the flask).
    """
    start = time.perf_counter()
    fast = compile_fast_polar_kernels()
    batch = compile_socp_batch_kernels()
    return {"fast_polar": fast, "socp_batch": batch, "total": time.perf_counter() - start}


def warmup_command() -> int:
    """``gripbench warmup``: say what compiles, compile it, print how long it took; 0."""
    cold = cold_kernels()
    silence_notice()  # the line below says it; no second notice from the kernels
    print("compiling " + ", ".join(cold) if cold else "the kernels' cache is warm; loading",
          flush=True)
    seconds = warmup()
    print(f"numba kernels ready in {seconds['total']:.1f} s (fast polar LP and verification "
          f"{seconds['fast_polar']:.1f} s, exact batch SOCP {seconds['socp_batch']:.1f} s)")
    return 0
