"""The sweep's preflight: every method compiled once before the first task runs.

A misspelled option (``recovry``), solver (``qp/qpsolvers/osqpp``) or one that is not
installed makes every task of that method a failed row; found only after the sweep ran, it
has cost the whole sweep. :func:`preflight` compiles each method (with its options, and the
reference) on the first grasp of every scenario at the sweep's first resolution, and turns
the sweep's own input errors into one :class:`~gripbench.errors.InputError` before any work.
What depends on the grasp (not force-closure, a solver failing, a task that crashes) is
left to the tasks, which record it as rows.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import InputError, NotForceClosureError
from .tasks import Method, Task

__all__ = ["preflight"]


def preflight(tasks: Sequence[Task]) -> None:
    """Compile every method of the sweep once; raise one error naming each that cannot be.

    Raises
    ------
    InputError
        Listing, per method, the first grasp it could not be built for and why (the
        messages name the known options and solvers).
    """
    first: dict[str, Task] = {}
    for task in tasks:
        first.setdefault(task.scenario, task)
    problems: dict[str, str] = {}
    for task in first.values():
        J, K = task.resolutions()[0]
        methods: list[Method] = list(task.methods)
        if task.reference is not None and task.reference not in methods:
            methods.append(task.reference)
        for method in methods:
            name = method.label + "".join(f" {k}={v!r}" for k, v in method.options)
            if name in problems:
                continue
            try:
                method.compile(task.grasp, J, K)
            except NotForceClosureError:
                continue  # a property of this grasp: the task records it
            except InputError as exc:  # the sweep's settings: no grasp can be built
                problems[name] = (f"{name} (scenario {task.scenario}, case {task.case}, "
                                  f"model {task.model}): "
                                  f"{type(exc).__name__}: {exc}")
            except Exception:  # anything else is the task's to record as a row
                continue
    if problems:
        raise InputError(
            "the sweep's methods cannot be built, nothing was run:\n  "
            + "\n  ".join(problems.values())
        )
