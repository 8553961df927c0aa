"""Print the cost of every quality metric, linearized and exact, on four grasps (Markdown).

The table of docs/quality.md: LPs, seconds, final gap and why each computation stopped, each
call at ``time_limit=60`` (pass another as the first argument). Run it alone on a quiet
machine for timings worth quoting; the LP counts do not depend on the machine.

    python benchmarks/quality_costs.py [time_limit]
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np

import gripbench as gb

S3 = np.sqrt(3)


def grasps() -> dict[str, gb.Grasp]:
    """Return the four grasps of the table, by name."""
    hard = gb.HardFinger(0.5)
    triple = gb.Grasp([
        gb.Contact((1, 0, 0), (-1, 0, 0), model=hard),
        gb.Contact((-0.5, S3 / 2, 0), (0.5, -S3 / 2, 0), model=hard),
        gb.Contact((-0.5, -S3 / 2, 0), (0.5, S3 / 2, 0), model=hard),
    ])
    soft = gb.SoftFinger(mu=0.5, mu_s=0.1, model="elliptical")
    square = [(1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
    coplanar = gb.Grasp([gb.Contact(p, -np.array(p, float), model=soft) for p in square])
    return {
        "flask (linear)": gb.scenarios.whirling_flask("linear").grasp,
        "flask (elliptical)": gb.scenarios.whirling_flask("elliptical").grasp,
        "planar hard triple, mu 0.5": triple,
        "4 coplanar soft-elliptical": coplanar,
    }


def main(time_limit: float = 60.0) -> None:
    """Print the table."""
    warnings.simplefilter("ignore", gb.GripbenchWarning)  # the table says where it stopped
    print("| grasp | metric | exact | method | LPs | seconds | gap | stop |")
    print("|---|---|---|---|---|---|---|---|")
    runs = [("epsilon", False), ("epsilon", True), ("epsilon_linf", False),
            ("epsilon_linf", True), ("volume", False)]
    for name, grasp in grasps().items():
        for metric, exact in runs:
            start = time.perf_counter()
            q = gb.grasp_quality(grasp, metric=metric, exact=exact, time_limit=time_limit)
            seconds = time.perf_counter() - start
            print(f"| {name} | {metric} | {exact} | {q.method} | {q.n_lps} | {seconds:.2f} | "
                  f"{q.gap:.1e} | {q.stop} |", flush=True)


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 60.0)
