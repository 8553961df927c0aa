"""Real objects: meshes from pybullet_data, their mass properties, and grasps sampled on them.

Needs the ``objects`` extra (``pip install "gripbench[objects]"``: trimesh with its ray and
proximity accelerators, and pybullet's wheel for its meshes). Importing this package
imports none of it; the first call that needs a mesh does, and without the extra raises
:class:`MissingExtraError` (an :class:`~gripbench.InputError`) naming the extra.

>>> import gripbench.objects as go
>>> obj = go.load("bunny")                                  # doctest: +SKIP
>>> grasps = go.sample_grasps(obj, n_fingers=3, n=5)        # doctest: +SKIP
>>> obj.gravity_wrench()                                    # doctest: +SKIP

See ``docs/objects.md``.
"""

from __future__ import annotations

from gripbench.objects.catalog import catalog, from_mesh, load
from gripbench.objects.extra import INSTALL, MissingExtraError
from gripbench.objects.plotting import plot_grasp
from gripbench.objects.rigid import RigidObject
from gripbench.objects.sampling import SamplingError, default_model, sample_grasps

__all__ = [
    "INSTALL",
    "MissingExtraError",
    "RigidObject",
    "SamplingError",
    "catalog",
    "default_model",
    "from_mesh",
    "load",
    "plot_grasp",
    "sample_grasps",
]
