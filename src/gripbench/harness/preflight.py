"""The sweep's preflight: every method compiled once before the first task runs.

A misspelled option (``recovry``), solver (``qp/qpsolvers/osqpp``) or one that is not
installed makes every task of that method a failed row; found only after the sweep ran, it
has cost the whole sweep. :func:`preflight` compiles each method (with its options, and the
reference) on the first grasp of every scenario at the sweep's first resolution, and turns
the sweep's own input errors into one :class:`~gripbench.errors.InputError` before any work.
What depends on the grasp (not force-closure, a solver failing, a task that crashes) is
left to the tasks, which record it as rows.

Plugins' per-row metrics (:mod:`.row_metrics`) run on the rows of the whole
sweep after it ran, so a metric that raises would cost the sweep too: when metrics are
registered, :func:`preflight` runs the first task on its first wrench at its first
resolution, untimed, and asks every metric for those rows; one that raises or returns
the wrong values is a :class:`~gripbench.errors.PluginError` before any work.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from gripbench.errors import GripbenchError, InputError, NotForceClosureError, PluginError
from gripbench.harness.tasks import Method, Task, run_task_safe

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
    if tasks:
        check_metrics(tasks[0])


def check_metrics(task: Task) -> None:
    """Ask every registered per-row metric for the rows of one wrench of ``task``.

    The task runs on its first wrench at its first resolution, untimed, in one mode.

    Raises
    ------
    PluginError
        Naming each metric that raises or returns what :func:`~.row_metrics.
        add_metrics` refuses, with its error.
    """
    import pandas as pd

    from gripbench.harness.row_metrics import add_metrics, metrics

    names = metrics()
    if not names or not task.n_wrenches:
        return
    (J, K), *_ = task.resolutions()
    sample = replace(task, wrenches=task.wrenches[:1], J=(J,), K=(K,), timing=False,
                     modes=task.modes[:1])
    rows = pd.DataFrame(run_task_safe(sample))
    failures = []
    for name in names:
        try:
            add_metrics(rows, [name])
        except GripbenchError as exc:
            failures.append(f"{name}: {exc}")
    if failures:
        raise PluginError(
            f"per-row metric(s) fail on the rows of one wrench (scenario {task.scenario}, "
            f"case {task.case}), nothing was run:\n  " + "\n  ".join(failures))
