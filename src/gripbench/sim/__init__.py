"""Contacts from simulators: a MuJoCo or PyBullet grasp as a gripbench grasp with its forces.

``import gripbench.sim`` imports no simulator; :func:`from_mujoco` and :func:`from_pybullet`
import theirs when called (extras ``[mujoco]``, ``[pybullet]``, ``[sim]``), and a missing
one is a :class:`SimulatorNotInstalledError` (an :class:`~gripbench.InputError`) that names
the extra. See ``docs/simulators.md``.
"""

from __future__ import annotations

from gripbench.sim.mujoco_import import from_mujoco
from gripbench.sim.pybullet_import import from_pybullet
from gripbench.sim.requirements import SimulatorNotInstalledError
from gripbench.sim.simgrasp import SimGrasp

__all__ = ["SimGrasp", "SimulatorNotInstalledError", "from_mujoco", "from_pybullet"]
