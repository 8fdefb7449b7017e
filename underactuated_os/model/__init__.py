"""Robot models: loading a URDF arm with passive joints, its dynamics terms, generated planar chains."""

from .chains import planar_chain, write_planar_chain
from .loading import bundled_robots, erd_names, load_robot, urdf_dir
from .robot import Payload, Robot, Terms

__all__ = ["Payload", "Robot", "Terms", "bundled_robots", "erd_names", "load_robot", "planar_chain", "urdf_dir",
           "write_planar_chain"]
