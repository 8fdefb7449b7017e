"""200 x 200 dynamic-singularity maps of the bundled arms (target < 0.1 s each)."""

import numpy as np
import pytest

from underactuated_os import Cartesian, JointCoordinates, Stack, load_robot, singularity_map


@pytest.mark.parametrize("name", ["arai2dof", "planar3", "vertical2"])
def test_singularity_map(benchmark, record_ratio, name):
    robot = load_robot(name)
    coords = Cartesian(robot, axes="xz" if name == "vertical2" else "xy")
    if robot.n_active > coords.size:
        coords = Stack(coords, JointCoordinates(robot, list(robot.active_joints[2:])))
    active = list(coords.names[: robot.n_active])
    th = np.linspace(-np.pi, np.pi, 200)
    grid = {robot.joint_names[0]: th, robot.joint_names[1]: th}
    benchmark.pedantic(lambda: singularity_map(robot, coords, active, grid), rounds=5, warmup_rounds=1)
    record_ratio("singularity map [s]", name, benchmark.stats.stats.median)


def _per_point_loop(robot, coords, active, grid, q_fixed):
    """The per-point reference: one coords.evaluate, one robot.terms and one measure per grid point."""
    from underactuated_os.singularity import singularity_measures

    rows = coords.index(active)
    names = list(grid)
    zero = np.zeros(robot.nv)
    for a in np.array(np.meshgrid(*grid.values(), indexing="ij")).reshape(len(grid), -1).T:
        q = np.array(q_fixed, dtype=float)
        q[[robot.joint_index(n) for n in names]] = a
        singularity_measures(coords.evaluate(q, zero).jacobian[rows], robot.terms(q, zero).M_p)


@pytest.mark.parametrize("joints", [(0, 1), (1, 2)])
def test_ur5_stacked_map(benchmark, record_ratio, joints):
    """ur5 (wrist 3 passive), tip x, y, z and two wrist angles: the 200 x 200 map (target < 0.5 s) and its time per
    point over the per-point loop's (timed on a 40 x 50 sub-grid), interleaved, median of 5 rounds."""
    import time

    from underactuated_os.studies.arms import arm_coordinates

    robot = load_robot("ur5", passive=["wrist_3_joint"])
    coords = arm_coordinates(robot)
    active = list(coords.names[: robot.n_active])
    q_fixed = np.array([0.1, -1.0, 1.2, -0.5, 0.7, 0.3])
    th = np.linspace(-np.pi, np.pi, 200)
    names = (robot.joint_names[joints[0]], robot.joint_names[joints[1]])
    grid = {names[0]: th, names[1]: th}
    sub = {names[0]: th[::5], names[1]: th[::4]}
    ratios, walls, cpus = [], [], []
    for _ in range(5):
        t0 = time.perf_counter()
        _per_point_loop(robot, coords, active, sub, q_fixed)
        t1, c1 = time.perf_counter(), time.process_time()
        singularity_map(robot, coords, active, grid, q_fixed=q_fixed)
        t2, c2 = time.perf_counter(), time.process_time()
        ratios.append(((t2 - t1) / th.size**2) / ((t1 - t0) / (th[::5].size * th[::4].size)))
        walls.append(t2 - t1)
        cpus.append(c2 - c1)
    benchmark.pedantic(lambda: singularity_map(robot, coords, active, grid, q_fixed=q_fixed), rounds=3,
                       warmup_rounds=0)
    label = f"ur5 stack q{joints[0] + 1},q{joints[1] + 1}"
    record_ratio("map / per-point loop", label, float(np.median(ratios)))
    record_ratio("map 200x200 wall [s]", label, float(np.median(walls)))
    record_ratio("map 200x200 cpu [s]", label, float(np.median(cpus)))
