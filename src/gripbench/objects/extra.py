"""The optional ``objects`` extra: import trimesh and pybullet_data only when asked.

:func:`require` returns the ``trimesh`` module, or raises :class:`MissingExtraError` (an
:class:`~gripbench.InputError`) that names the extra to install, never a raw
``ModuleNotFoundError``. Nothing here is imported by ``import gripbench``.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

from gripbench.errors import InputError

__all__ = ["INSTALL", "MissingExtraError", "data_path", "require"]

INSTALL = 'pip install "gripbench[objects]"'
"""The command that installs what real objects need."""


class MissingExtraError(InputError):
    """A real-object feature was used without the ``objects`` extra installed."""


def _module(name: str, what: str) -> ModuleType:
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise MissingExtraError(
            f"gripbench.objects needs {name} ({what}), which is not installed: {INSTALL}"
        ) from exc


def require() -> ModuleType:
    """Return the ``trimesh`` module (:class:`MissingExtraError` without the extra)."""
    return _module("trimesh", "meshes, mass properties and ray casts")


def data_path() -> Path:
    """Return the folder of the meshes pybullet's wheel ships (``pybullet_data``)."""
    module = _module("pybullet_data", "the meshes shipped with pybullet's wheel")
    return Path(module.getDataPath())
