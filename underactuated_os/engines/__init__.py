"""Simulation engines: the plants behind ``simulate(..., engine=...)``, registered by name on import.

``"pinocchio"`` and ``"compiled"`` (:mod:`.pinocchio`; the compiled one needs CasADi and a C compiler, see
:mod:`.compiled`) and ``"mujoco"`` (:mod:`.mujoco`, the same URDF in MuJoCo: an independent check of our
dynamics). MuJoCo and CasADi are imported only when their engine is used.
"""

from .mujoco import MujocoJointMap, MujocoPlant, build_mujoco_model, compare_dynamics, mujoco_urdf, simulate_mujoco
from .pinocchio import PinocchioPlant

__all__ = ["MujocoJointMap", "MujocoPlant", "PinocchioPlant", "build_mujoco_model", "compare_dynamics", "mujoco_urdf",
           "simulate_mujoco"]
