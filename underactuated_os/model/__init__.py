"""Robot models: loading a URDF arm with passive joints, its dynamics terms, generated planar chains."""

from .chains import planar_chain, write_planar_chain
from .erd import ErdEntry, erd_catalog
from .friction import DryFriction
from .loading import bundled_robots, erd_names, load_robot, movable_joint_names, source_urdf, urdf_dir
from .robot import Payload, Robot, Terms
from .urdf import UrdfTree, read_urdf_tree

__all__ = ["DryFriction", "ErdEntry", "Payload", "Robot", "Terms", "UrdfTree",
           "bundled_robots", "erd_catalog", "erd_names",
           "load_robot", "movable_joint_names", "planar_chain", "read_urdf_tree", "source_urdf", "urdf_dir",
           "write_planar_chain"]
