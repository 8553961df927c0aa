"""Whether numba's cache of gripbench's kernels is warm (``gripbench warmup`` warms it).

The fast polar LP, the exact batch SOCP and the verification run numba kernels compiled
on first use and cached beside their source (``__pycache__``, or ``NUMBA_CACHE_DIR``).
The first use on a machine, or after a change of the source or of numba, compiles them:
minutes on a loaded laptop, silent, so that a first ``gripbench report`` looked hung.
:func:`cold_kernels` reads numba's cache index the way numba does (its version and the
source's hash) without importing the kernels; :func:`before_compile`, called by each
kernel module before numba compiles it, prints one line on stderr (once per process, from
the library, so that a notebook or script sees it too, not only the CLI) when that module's
cache is cold; :func:`.kernel_warmup.warmup` compiles everything at once.
``GRIPBENCH_QUIET_COMPILE=1`` silences the line.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
from pathlib import Path
from typing import TextIO

__all__ = ["KERNEL_MODULES", "before_compile", "cold_kernels", "is_cold", "notify_if_cold",
           "silence_notice"]

KERNEL_MODULES = (
    "verify/kernel",
    "programs/fast_polar/facet_kernel",
    "programs/fast_polar/simplex_kernel",
    "programs/fast_polar/active_set_kernel",
    "programs/socp_batch/ipm_kernel",
    "programs/socp_batch/ipm_single",
)
"""The modules holding cached numba kernels, relative to the package folder. A module of
helpers that numba inlines into a kernel (``programs/socp_batch/lane_algebra``, for one) has
no cache of its own and is not listed; its kernel's module records its hash."""

_NOTIFIED = False


def _package_dir() -> Path:
    return Path(__file__).resolve().parent


def _cache_dirs(source: Path) -> list[Path]:
    """Where numba keeps the cache of ``source``, in the order its locators try."""
    from numba.core import caching, config

    if config.CACHE_DIR:
        sub = caching.UserProvidedCacheLocator.get_suitable_cache_subpath(str(source))
        return [Path(config.CACHE_DIR) / sub]
    dirs = [source.parent / "__pycache__"]
    wide = getattr(caching, "UserWideCacheLocator", None)
    if wide is not None:
        try:
            from numba.misc.appdirs import AppDirs

            root = AppDirs(appname="numba", appauthor=False).user_cache_dir
            dirs.append(Path(root) / wide.get_suitable_cache_subpath(str(source)))
        except (ImportError, AttributeError):
            pass
    return dirs


def _fresh(index: Path, version: str, stamp: bytes) -> bool:
    """Whether one numba index file is of this numba and this source (as numba checks)."""
    try:
        with open(index, "rb") as fh:
            if pickle.load(fh) != version:
                return False
            saved, overloads = pickle.loads(fh.read())
    except Exception:  # an unreadable index: numba recompiles
        return False
    return saved == stamp and bool(overloads)


def is_cold(source: Path) -> bool:
    """Whether numba would compile the kernels of ``source`` now (no cache, or a stale one).

    numba keeps one index per function (``<module>.<function>-<line>.pyXY.nbi``) and never
    deletes those of an older source, whose functions stood on other lines: such leftovers
    sit beside the current ones. Each index records the hash of the whole source file, so
    one index of this source and this numba means the module was compiled as it is now
    (its functions compile together: at import with explicit signatures, or on the first
    call of the entry kernel); none means it compiles.
    """
    import numba

    stamp = hashlib.sha256(source.read_bytes()).digest()
    indexes = [p for d in _cache_dirs(source) for p in d.glob(f"{source.stem}.*.nbi")]
    return not any(_fresh(p, numba.__version__, stamp) for p in indexes)


def cold_kernels() -> list[str]:
    """Return the kernel modules numba would compile now (no cache, or a stale one)."""
    cold = []
    for name in KERNEL_MODULES:
        source = _package_dir() / f"{name}.py"
        if source.exists() and is_cold(source):
            cold.append(name)
    return cold


def _print_notice(cold: list[str], stream: TextIO | None) -> None:
    global _NOTIFIED
    _NOTIFIED = True
    print(f"gripbench: compiling the numba kernels on first use ({', '.join(cold)}); this "
          "takes a few minutes once and is cached (`gripbench warmup` does it ahead)",
          file=stream or sys.stderr, flush=True)


def before_compile(module_file: str, stream: TextIO | None = None) -> bool:
    """Print the compile notice if the kernel module ``module_file`` is about to compile.

    Each kernel module calls this in its body, before its ``@njit`` decorators: with
    explicit signatures numba compiles (or loads from its cache) at import, so this is the
    moment a cold cache costs minutes. The line is printed once per process, and only when
    this module's cache is cold, so a call that compiles nothing prints nothing.

    Returns
    -------
    bool
        Whether the line was printed.
    """
    if _NOTIFIED or os.environ.get("GRIPBENCH_QUIET_COMPILE"):
        return False
    source = Path(module_file).resolve()
    try:
        cold = source.exists() and is_cold(source)
    except Exception:  # never let the notice break an import; numba reports its own faults
        return False
    if not cold:
        return False
    try:
        name = source.relative_to(_package_dir()).with_suffix("").as_posix()
    except ValueError:
        name = source.stem
    _print_notice([name], stream)
    return True


def notify_if_cold(stream: TextIO | None = None) -> bool:
    """Print one line (once per process) when any kernel's cache is cold.

    :func:`before_compile` is what the library calls, per kernel, when it is imported;
    this asks about all of them at once.

    Returns
    -------
    bool
        Whether the line was printed.
    """
    if _NOTIFIED or os.environ.get("GRIPBENCH_QUIET_COMPILE"):
        return False
    cold = cold_kernels()
    if not cold:
        return False
    _print_notice(cold, stream)
    return True


def silence_notice() -> None:
    """Print no compile notice in this process from now on (a caller says it instead)."""
    global _NOTIFIED
    _NOTIFIED = True
