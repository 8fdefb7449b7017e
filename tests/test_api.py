"""The public API: every exported name exists, and the version is set."""

import underactuated_os as uos


def test_all_names_exist():
    missing = [n for n in uos.__all__ if not hasattr(uos, n)]
    assert not missing
    assert uos.__all__ == sorted(uos.__all__)
    assert len(set(uos.__all__)) == len(uos.__all__)


def test_version():
    assert isinstance(uos.__version__, str) and uos.__version__.count(".") == 2


def test_bundled_robots():
    assert {"arai2dof", "planar3", "vertical2"} <= set(uos.bundled_robots())


def test_every_subpackage_is_packaged():
    """pyproject lists its packages by hand: every directory with an __init__.py must be in the list."""
    from pathlib import Path

    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10: the package depends on tomli there
        import tomli as tomllib

    root = Path(uos.__file__).resolve().parent
    listed = set(tomllib.loads((root.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(("underactuated_os", *p.parent.relative_to(root).parts)) for p in root.rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)


# The public names of version 0.1 (before the package was re-laid in sub-packages): all are kept.
NAMES_0_1 = (
    "ActuationError", "ArcPath", "BrakedJointControl", "Brakes", "Cartesian", "ComponentNotFound", "CompositePath",
    "Constant", "ControlCommand", "CoordinateError", "CoordinateState", "CurvePath", "DynamicSingularityError",
    "FrameNotFound", "FramedPath", "FunctionCoordinates", "JointCoordinates", "JointNotFound",
    "KinematicSingularityError", "Launch", "LinePath", "LookAhead", "MinimumJerk", "NameNotFound",
    "NonPhysicalModel", "OperationalCoordinates", "OperationalSpaceController", "Orientation", "PIDGains", "Path",
    "PathCoordinates", "PathError", "PathTrackingController", "Payload", "PointToPointSupervisor",
    "PointToPointTimes", "Polar", "Ramp", "Robot", "RobotNotFound", "Sensor", "SimulationError", "SimulationLog",
    "SingularityWarning", "SpecError", "SpeedProfile", "Stack", "Step", "StepOutput", "Supervisor", "Terms",
    "TrackingSupervisor", "URDFError", "UnderactuatedError", "UnsupportedJoint", "__version__", "bundled_robots",
    "coupling_measure", "damped_pinv", "dynamic_singularity", "eq11_torque", "initial_speed_for",
    "inverse_kinematics", "kinematic_conditioning", "load_robot", "lock_impact", "look_ahead",
    "minimum_initial_speed", "plan_launch", "planar_chain", "scaled_jacobian", "simulate", "singularity_map",
    "square_system_torque", "velocity_along_path", "write_planar_chain",
)


def test_public_names_of_0_1_are_kept():
    assert not [n for n in NAMES_0_1 if n not in uos.__all__]
