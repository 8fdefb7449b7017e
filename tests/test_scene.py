"""The meshcat scene of a run (viz/scene.py, through scene_commands): passive links in orange, brakes and ghost
following the log, several robots, the full URDF's geometry, typed errors."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

umsgpack = pytest.importorskip("umsgpack")
pytest.importorskip("meshcat")

from support.meshcat import (  # noqa: E402 - after the skips
    ORANGE,
    by_path,
    clips,
    frame_samples,
    matrix,
    object_colour,
    synthetic_log,
    unpack,
)

import underactuated_os as uos  # noqa: E402
from underactuated_os.studies.paper.experiments import run_experiment  # noqa: E402
from underactuated_os.viz import Actor, VisualizationError, record_html, scene_camera, scene_commands  # noqa: E402


@pytest.fixture(scope="module")
def fig8():
    _, log, plant = run_experiment("fig8")
    return plant, log


def test_brake_and_ghost_follow_the_log(fig8):
    plant, log = fig8  # brakes engaged during the 0.3 s launch, y (active) then tracks a ramp
    fps = 30.0
    commands = unpack(scene_commands(plant, log, fps=fps, rate=2.0))
    tracks = clips(commands)
    root = "/meshcat/uos/arai2dof"
    engaged = tracks[f"{root}/brakes/joint2/engaged"]["visible"]["keys"]
    released = tracks[f"{root}/brakes/joint2/released"]["visible"]["keys"]
    assert engaged[0]["value"] is True and engaged[-1]["value"] is False
    assert released[0]["value"] is False and released[-1]["value"] is True
    switch = [k["time"] / fps for k in engaged[1:] if k["value"] is False][0]
    t_release = log.t[np.argmax(~log.brake)]
    assert abs(switch - t_release) <= 1 / fps + 1e-9
    anim = [c for c in commands if c["type"] == "set_animation"][0]
    assert all(a["clip"]["fps"] == fps * 2.0 for a in anim["animations"])  # rate 2: twice real time
    # the ghost: y from x_des (the active component), x measured
    idx = frame_samples(log, fps)
    ghost = np.array([k["value"] for k in tracks[f"{root}/ghost"]["position"]["keys"]])
    assert len(ghost) == len(idx)
    np.testing.assert_allclose(ghost[:, 1], log.x_des[idx, 0], atol=1e-9)
    np.testing.assert_allclose(ghost[:, 0], log.component("x")[idx], atol=1e-9)
    # the desired path drawn when given
    path = np.column_stack([np.full(20, 0.4), np.linspace(-0.06, 0.26, 20), np.zeros(20)])
    objects = by_path(unpack(scene_commands(plant, log, fps=5, path_points=path)), "set_object")
    assert objects[f"{root}/path"]["object"]["object"]["type"] == "Line"


def test_several_robots_with_prefixes_and_offsets(arai, planar3):
    log_a, log_p = synthetic_log(arai, 0.5), synthetic_log(planar3, 0.5)
    commands = unpack(scene_commands([(arai, log_a), (planar3, log_p)], fps=10))
    transforms = by_path(commands, "set_transform")
    y_a = matrix(transforms["/meshcat/uos/arai2dof"])[1, 3]
    y_p = matrix(transforms["/meshcat/uos/planar3"])[1, 3]
    assert y_p - y_a > 2 * max(arai.reach(), planar3.reach())  # side by side, not overlapping
    objects = by_path(commands, "set_object")
    assert "/meshcat/uos/planar3/visuals/link3_0" in objects and "/meshcat/uos/arai2dof/visuals/link2_0" in objects
    # explicit prefixes and offsets, the same arm twice; the scene is shifted so that the camera's centre (the
    # middle of what the runs sweep, issue 18) is at the origin
    actors = [Actor(arai, log_a, prefix="left", offset=(0.0, -1.0, 0.0)),
              Actor(arai, log_a, prefix="right", offset=(0.0, 1.0, 0.0))]
    commands = unpack(scene_commands(actors, fps=10))
    transforms = by_path(commands, "set_transform")
    assert matrix(transforms["/meshcat/uos/left"])[1, 3] == pytest.approx(-1.0)
    assert matrix(transforms["/meshcat/uos/right"])[1, 3] == pytest.approx(1.0)
    centre, _, _ = scene_camera(actors, fps=10)
    np.testing.assert_allclose(matrix(transforms["/meshcat/uos"])[:3, 3], -centre, atol=1e-12)


def test_reduced_model_geometry_matches_the_full_urdf(panda):
    # fingers locked: robot.model is a reduced model
    assert panda.locked and panda.nq == 7
    log = synthetic_log(panda, 0.2, 0.1)
    commands = unpack(scene_commands(panda, log, fps=1))
    first = {}
    for c in commands:  # the first placement of every visual
        if c["type"] == "set_transform" and "/visuals/" in c["path"]:
            first.setdefault(c["path"].rsplit("/", 1)[1], matrix(c))
    full = pin.buildModelFromUrdf(str(panda.urdf_path))
    geom = pin.buildGeomFromUrdf(full, str(panda.urdf_path), pin.GeometryType.VISUAL, package_dirs=panda.package_dirs)
    q = pin.neutral(full)
    for name in full.names[1:]:
        jid = full.getJointId(name)
        value = panda.locked[name] if name in panda.locked else log.q[0][panda.model.joints[
            panda.model.getJointId(name)].idx_q]
        q[full.joints[jid].idx_q] = value
    data, gdata = full.createData(), pin.GeometryData(geom)
    pin.forwardKinematics(full, data, q)
    pin.updateGeometryPlacements(full, data, geom, gdata)
    assert len(first) == geom.ngeoms == 11  # the fingers' geometry is kept
    for i, go in enumerate(geom.geometryObjects):
        np.testing.assert_allclose(first[go.name], gdata.oMg[i].homogeneous, atol=1e-9, err_msg=go.name)
    objects = by_path(commands, "set_object")
    link4 = objects["/meshcat/uos/panda/visuals/panda_link4_0"]["object"]
    assert link4["geometries"][0]["type"] in ("_meshfile", "_meshfile_geometry") and object_colour(
        objects["/meshcat/uos/panda/visuals/panda_link4_0"]) == ORANGE
    assert objects["/meshcat/uos/panda/visuals/panda_link3_0"]["object"]["object"]["type"] == "_meshfile_object"


def test_bad_inputs_raise_typed_errors(tmp_path, fig6a, planar3):
    plant, log = fig6a
    with pytest.raises(VisualizationError, match="nq"):
        record_html(planar3, log, tmp_path / "x.html")
    with pytest.raises(VisualizationError, match="path_points"):
        scene_commands(plant, log, path_points=np.zeros((5, 4)))
    with pytest.raises(VisualizationError, match="rate"):
        scene_commands(plant, log, rate=0.0)
    with pytest.raises(uos.UnderactuatedError):
        scene_commands(plant, log, offset=(0.0, 1.0))
    assert not (tmp_path / "x.html").exists()
