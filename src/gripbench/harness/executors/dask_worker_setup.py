"""Set-up of the workers of gripbench's embedded Dask cluster (a Dask preload module).

Dask imports this module in every worker process it starts for
:class:`~.dask_cluster.DaskExecutor` and calls :func:`dask_setup`.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

__all__ = ["dask_setup"]


def dask_setup(worker: Any) -> None:
    """Make the worker process ignore SIGINT.

    Ctrl-C at a terminal reaches the whole process group; the driver handles it (it stops
    the sweep and closes the cluster), so the workers must neither die of it nor print a
    ``KeyboardInterrupt`` traceback each.
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
