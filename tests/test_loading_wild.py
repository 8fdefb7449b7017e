"""Loading URDFs as found in the wild: a missing world link, duplicate link/joint names, no tip frame, mimic and
continuous joints, structural errors; ``uos list`` probing example-robot-data; ``uos view`` on an ERD log; no
engine file in the current directory."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import underactuated_os as uos
from underactuated_os.cli.main import main
from underactuated_os.model import erd_catalog, movable_joint_names, read_urdf_tree

L1, C1, M1, I1 = 0.3, 0.3, 0.6, 0.005  # upper link: length, centre of mass, mass [kg], inertia about y [kg m^2]
C2, M2, I2 = 0.2, 0.5, 0.002  # lower link
BASE_Z = 1.0

# Written like DFKI's double-pendulum URDFs: the root joint's parent is "world", which no <link> defines.
DOUBLE_PENDULUM = f"""<?xml version="1.0"?>
<robot name="dfki_double_pendulum">
  <link name="base_link"><visual><geometry><mesh filename="meshes/base.stl"/></geometry></visual></link>
  <joint name="base_weld" type="fixed">
    <parent link="world"/><child link="base_link"/><origin xyz="0 0 {BASE_Z}" rpy="0 0 0"/>
  </joint>
  <link name="upper_link">
    <inertial><origin xyz="0 0 -{C1}"/><mass value="{M1}"/>
      <inertia ixx="{I1}" ixy="0" ixz="0" iyy="{I1}" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="upper_link"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="20"/>
  </joint>
  <link name="lower_link">
    <inertial><origin xyz="0 0 -{C2}"/><mass value="{M2}"/>
      <inertia ixx="{I2}" ixy="0" ixz="0" iyy="{I2}" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_link"/><child link="lower_link"/><origin xyz="0 0 -{L1}"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="20"/>
  </joint>
  <link name="tip_link"/>
  <joint name="tip_weld" type="fixed">
    <parent link="lower_link"/><child link="tip_link"/><origin xyz="0 0 -0.2"/>
  </joint>
</robot>
"""


def _write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def _link(name: str) -> str:
    return (f'<link name="{name}"><inertial><mass value="0.5"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')


def _joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    limit = '<limit lower="-3" upper="3" effort="10" velocity="5"/>' if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>{limit}{extra}</joint>')


def _robot(*parts: str) -> str:
    return '<?xml version="1.0"?><robot name="made">' + "".join(parts) + "</robot>"


# ---------------------------------------------------------------------------------------------------- world base
@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    path = _write(tmp_path_factory.mktemp("dfki"), "double_pendulum.urdf", DOUBLE_PENDULUM)
    return uos.load_robot(path, passive=["elbow"])


def test_world_parent_loads_as_fixed_base(pendulum):
    r = pendulum
    assert r.joint_names == ("shoulder", "elbow") and r.passive_joints == ("elbow",)
    assert r.tip == "tip_link" and r.tip_source == "last link"
    assert "the last link's origin" in r.summary()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 2)
        # tip position: rotations about y of links hanging along -z from the base at z = BASE_Z
        expected = [-L1 * np.sin(q[0]) - 0.2 * np.sin(q[0] + q[1]), 0.0,
                    BASE_Z - L1 * np.cos(q[0]) - 0.2 * np.cos(q[0] + q[1])]
        np.testing.assert_allclose(r.frame_position(q), expected, atol=1e-12)
        # the closed-form inertia matrix of a double pendulum
        c = np.cos(q[1])
        m22 = I2 + M2 * C2**2
        m12 = m22 + M2 * L1 * C2 * c
        m11 = I1 + M1 * C1**2 + I2 + M2 * (L1**2 + C2**2 + 2 * L1 * C2 * c)
        np.testing.assert_allclose(r.terms(q, np.zeros(2)).M, [[m11, m12], [m12, m22]], atol=1e-12)


def test_world_parent_on_mujoco(pendulum):
    pytest.importorskip("mujoco")
    from underactuated_os.engines.mujoco import compare_dynamics

    rng = np.random.default_rng(4)
    for _ in range(5):
        q, v, u = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), np.array([rng.uniform(-1, 1), 0.0])
        ours, theirs = compare_dynamics(pendulum, q, v, u)
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)


def test_normalized_text_adds_the_base_and_absolute_meshes(pendulum, tmp_path):
    text = pendulum.urdf_text()
    root = ET.fromstring(text)
    assert [el.get("name") for el in root.findall("link")][0] == "world"
    (mesh,) = root.iter("mesh")
    assert mesh.get("filename") == str(pendulum.urdf_path.resolve().parent / "meshes" / "base.stl")
    # a URDF that needs nothing keeps its file
    arai = uos.load_robot("arai2dof")
    assert arai.urdf_xml is None and arai.urdf_text() == arai.urdf_path.read_text()


# ---------------------------------------------------------------------------------------------------- so100
def test_so100_duplicate_names_load():
    r = uos.load_robot("so100", passive=["wrist_flex"])
    assert r.joint_names == ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll")
    assert r.frame_names.count("gripper") == 2 and r.locked == {"gripper": 0.0} and r.has_frame(r.tip)
    # against the full model (gripper at 0): the same inertia matrix and frame placements
    full = pin.buildModelFromUrdf(str(r.urdf_path))
    data = full.createData()
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = rng.uniform(-1, 1, r.nq)
        q_full = np.concatenate([q, [0.0]])
        M_full = pin.crba(full, data, q_full)
        np.testing.assert_allclose(r.terms(q, np.zeros(r.nv)).M, M_full[:5, :5], atol=1e-12)
        pin.framesForwardKinematics(full, data, q_full)
        for name in ("gripper", "jaw"):
            fid = full.getFrameId(name, pin.BODY)
            np.testing.assert_allclose(r.frame_position(q, name), data.oMf[fid].translation, atol=1e-12)


def test_so100_unlocked_and_info(capsys):
    r = uos.load_robot("so100", passive=["wrist_flex"], lock=[])
    assert "gripper" in r.joint_names and r.has_frame(r.tip)
    assert main(["info", "so100"]) == 0
    out = capsys.readouterr().out
    assert "robot so100" in out and "showing 'wrist_roll' as passive" in out
    assert main(["info", "so100", "--passive", "wrist_flex"]) == 0


# ---------------------------------------------------------------------------------------------------- tips
def test_default_tip_is_last_link_through_fixed_joints(tmp_path):
    text = _robot(_link("base"), _link("l1"), _link("l2"), '<link name="flange"/>', '<link name="tool"/>',
                  _joint("j1", "base", "l1"), _joint("j2", "l1", "l2"), _joint("f", "l2", "flange", "fixed"),
                  _joint("t", "flange", "tool", "fixed"))
    r = uos.load_robot(_write(tmp_path, "chain.urdf", text), passive=["j2"])
    assert r.tip == "tool" and r.tip_source == "last link"
    assert uos.load_robot(tmp_path / "chain.urdf", passive=["j2"], tip="l2").tip_source == "given"


def test_tree_needs_a_tip(tmp_path):
    text = _robot(_link("base"), _link("a"), _link("b1"), _link("b2"), _joint("j0", "base", "a"),
                  _joint("j1", "a", "b1"), _joint("j2", "a", "b2"))
    path = _write(tmp_path, "tree.urdf", text)
    with pytest.raises(uos.TipError, match=r"tip='FRAME'.*\['b1', 'b2'\]"):
        uos.load_robot(path, passive=["j1"])
    r = uos.load_robot(path, passive=["j1"], tip="b2")
    assert r.tip == "b2"
    # locking one branch leaves a serial chain, whose last link is the default tip
    assert uos.load_robot(path, passive=["j1"], lock=["j2"]).tip == "b1"


# ---------------------------------------------------------------------------------------------------- mimic
def test_mimic_follower_locked_with_its_leader(tmp_path):
    text = _robot(_link("base"), _link("l0"), _link("l1"), _link("f1"), _link("f2"), _joint("j0", "base", "l0"),
                  _joint("j1", "l0", "l1"), _joint("g1", "l1", "f1", "prismatic"),
                  _joint("g2", "l1", "f2", "prismatic", '<mimic joint="g1" multiplier="-2" offset="0.01"/>'))
    path = _write(tmp_path, "mimic.urdf", text)
    with pytest.raises(uos.UnsupportedJoint, match=r"mimics joint 'g1'.*lock=\['g1', 'g2'\].*<mimic>"):
        uos.load_robot(path, passive=["j1"], tip="l1")
    r = uos.load_robot(path, passive=["j1"], tip="l1", lock={"g1": 0.03})
    assert r.joint_names == ("j0", "j1") and r.locked == pytest.approx({"g1": 0.03, "g2": -2 * 0.03 + 0.01})
    # the follower's link sits where the full model puts it with g2 = -2 g1 + 0.01 (the x axis: joint z axes)
    full = pin.buildModelFromUrdf(str(path))
    data = full.createData()
    q_full = np.array([-0.2, 0.4, 0.03, -0.05])
    pin.framesForwardKinematics(full, data, q_full)
    np.testing.assert_allclose(r.frame_position(np.array([-0.2, 0.4]), "f2"),
                               data.oMf[full.getFrameId("f2", pin.BODY)].translation, atol=1e-12)
    # a sole ERD arm with a mimic finger: panda's defaults lock both fingers; lock=[] is refused with the fix
    with pytest.raises(uos.UnsupportedJoint, match="panda_finger_joint2"):
        uos.load_robot("panda", passive=["panda_joint4"], lock=[])


def test_continuous_joints_load_and_lock(tmp_path):
    text = _robot(_link("base"), _link("l1"), _link("l2"), _link("l3"), '<link name="end"/>',
                  _joint("j1", "base", "l1", "continuous"), _joint("j2", "l1", "l2", "continuous"),
                  _joint("j3", "l2", "l3", "continuous"), _joint("e", "l3", "end", "fixed"))
    path = _write(tmp_path, "cont.urdf", text)
    r = uos.load_robot(path, passive=["j2"])
    assert (r.nq, r.nv, r.tip) == (6, 3, "end")
    angles = np.array([0.3, -1.1, 0.5])
    # joints 0.3 m apart along x, rotating about z
    cum = np.cumsum(angles)
    expected = [0.3 + 0.3 * np.cos(cum).sum(), 0.3 * np.sin(cum).sum(), 0.0]
    np.testing.assert_allclose(r.frame_position(r.configuration(angles)), expected, atol=1e-12)
    # a continuous joint can be locked at an angle
    locked = uos.load_robot(path, passive=["j2"], lock={"j1": 0.3})
    assert locked.joint_names == ("j2", "j3") and locked.nq == 4
    np.testing.assert_allclose(locked.frame_position(locked.configuration(angles[1:])), expected, atol=1e-12)


# ---------------------------------------------------------------------------------------------------- errors
@pytest.mark.parametrize("parts,match", [
    ((_link("base"), _link("l1"), _joint("j", "base", "l1"), _joint("j", "l1", "base")), "joint name"),
    ((_link("base"), _link("base"), ), "link name"),
    ((_link("base"), _joint("j", "base", "nowhere")), "child link 'nowhere'"),
    ((_link("base"), _link("l1"), _link("l2"), _joint("a", "base", "l2"), _joint("b", "l1", "l2")),
     "child of several joints"),
    ((_link("l1"), _link("l2"), _joint("a", "world", "l1"), _joint("b", "ground", "l2")), "not defined"),
])
def test_structure_errors_are_typed(tmp_path, parts, match):
    with pytest.raises(uos.URDFError, match=match):
        uos.load_robot(_write(tmp_path, "bad.urdf", _robot(*parts)), passive=["a"])


def test_read_tree_ignores_transmission_joints(tmp_path):
    text = _robot(_link("base"), _link("l1"), _joint("j1", "base", "l1"),
                  '<transmission name="t"><joint name="j1"/><actuator name="m"/></transmission>')
    tree = read_urdf_tree(ET.fromstring(text), "x.urdf")
    assert [j.name for j in tree.joints] == ["j1"] and tree.root == "base" and tree.missing_base is None


# ---------------------------------------------------------------------------------------------------- uos list
def test_list_shows_only_what_loads(capsys, monkeypatch):
    from example_robot_data import robots_loader

    def no_build(self, *a, **k):  # the probe must not build any example-robot-data model
        raise AssertionError("a loader was instantiated")

    monkeypatch.setattr(robots_loader.RobotLoader, "__init__", no_build)
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    monkeypatch.undo()
    arms_line = next(line for line in out.splitlines() if line.startswith("example-robot-data arms"))
    arms = arms_line.split(":", 1)[1].strip().split(", ")
    assert {"ur5", "panda", "so100", "xarm7", "z1", "kinova"} <= set(arms)
    assert not {"anymal", "talos", "solo12", "go2", "romeo", "baxter"} & set(arms)
    assert "floating-base" in out and "not listed" in out
    for name in arms:  # every listed arm loads with its last joint passive
        r = uos.load_robot(name, passive=movable_joint_names(name)[-1:])
        assert r.has_frame(r.tip)
    kinds = {e.name: e.kind for e in erd_catalog()}
    assert kinds["anymal"] == "floating" and kinds["baxter"] == "mimic"
    with pytest.raises(uos.UnsupportedJoint, match="floating-base"):
        uos.load_robot("anymal", passive=["LF_HFE"])
    for name, kind in kinds.items():
        if kind == "tree":
            with pytest.raises(uos.TipError):
                uos.load_robot(name, passive=movable_joint_names(name)[-1:])


# ---------------------------------------------------------------------------------------------------- uos view
def _ur5_log(tmp_path, robot):
    coords = uos.JointCoordinates(robot, list(robot.active_joints))
    ctrl = uos.OperationalSpaceController(robot, coords, list(coords.names), uos.PIDGains.triple_pole(10.0))
    q0 = robot.configuration(np.array([0.04, 1.35, -1.07, 1.35, -0.56, -0.23]))
    log = uos.simulate(robot, ctrl, q0, None, 0.02, reference=uos.Step(coords.value(q0)))
    return log.save_npz(tmp_path / f"{robot.name}.npz")


@pytest.mark.parametrize("how", ["name", "path"])
def test_view_html_of_an_erd_log(tmp_path, capsys, how):
    pytest.importorskip("meshcat")
    source = "ur5" if how == "name" else str(uos.load_robot("ur5", passive=["wrist_3_joint"]).urdf_path)
    robot = uos.load_robot(source, passive=["wrist_3_joint"])
    npz = _ur5_log(tmp_path, robot)
    out = tmp_path / "view.html"
    assert main(["view", str(npz), "--html", str(out)]) == 0
    html = out.read_text()
    assert len(html) > 100_000  # the arm's meshes are embedded
    assert "could not be found" not in capsys.readouterr().err


def test_view_of_a_renamed_file_does_not_load_the_erd_arm(tmp_path):
    """A file named like an ERD arm (ur5.urdf) is reloaded from its path, not replaced by example-robot-data's."""
    from underactuated_os.viz import robot_for_log

    path = _write(tmp_path, "ur5.urdf", DOUBLE_PENDULUM)
    robot = uos.load_robot(path, passive=["elbow"])
    coords = uos.JointCoordinates(robot, ["shoulder"])
    ctrl = uos.OperationalSpaceController(robot, coords, ["shoulder"], uos.PIDGains.triple_pole(10.0))
    log = uos.simulate(robot, ctrl, np.array([0.3, 0.1]), None, 0.01, reference=uos.Step([0.3]))
    back = robot_for_log(uos.SimulationLog.load(log.save_npz(tmp_path / "run.npz")))
    assert back.urdf_path == path and back.joint_names == ("shoulder", "elbow")


# ---------------------------------------------------------------------------------------------------- no files
def test_diverging_mujoco_run_writes_no_file(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    r = uos.load_robot("arai2dof")
    q0 = uos.inverse_kinematics(uos.Cartesian(r), (0.4, 0.0), (0.0, 1.5))
    # a 3000 rad/s triple pole at a 2 ms period is an unstable discrete loop: MuJoCo's QACC check fires
    ctrl = uos.OperationalSpaceController(r, uos.Cartesian(r), ["y"], uos.PIDGains.triple_pole(3000.0))
    with pytest.raises(uos.SimulationError, match="MuJoCo says"):
        uos.simulate(r, ctrl, q0, None, 1.0, reference=uos.Step([0.05]), engine="mujoco", torque_limit=np.inf)
    assert list(tmp_path.iterdir()) == []
