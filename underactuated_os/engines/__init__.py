"""Independent simulation engines: the same closed loop against another physics library.

MuJoCo is imported only when one of these functions is called (``pip install mujoco``).
"""

from .mujoco import MujocoJointMap, build_mujoco_model, compare_dynamics, mujoco_urdf, simulate_mujoco

__all__ = ["MujocoJointMap", "build_mujoco_model", "compare_dynamics", "mujoco_urdf", "simulate_mujoco"]
