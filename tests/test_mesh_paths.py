"""Mesh and resource paths of a URDF resolve only inside its folder and its packages' folders (issue 15 item 6).

Hostile URDFs are written here: the bundled arai2dof with a mesh added to link1, named in every way that leads out
of the URDF's folder (``../``, an absolute path, ``file://``, ``package://../..``, ``package://pkg/../..``, a symbolic
link, a texture, a Collada mesh's image), and the same names leading inside, which must keep working.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.exceptions import ResourcePathError
from underactuated_os.model.resources import check_resource_file, check_urdf_resources, resolve_resource
from underactuated_os.viz import record_html

SECRET = "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\n# the-secret-outside-the-folder\nf 1 2 3\n"
INSIDE = "v 0 0 0\nv 0.02 0 0\nv 0 0.02 0\n# a-mesh-inside-the-folder\nf 1 2 3\n"


def _dae(image: str) -> str:
    return f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_images><image id="img" name="img"><init_from>{image}</init_from></image></library_images>
</COLLADA>
"""


@pytest.fixture
def site(tmp_path):
    """A folder ``robot/`` (the URDF's, with ``meshes/inside.obj``) and a ``secret.obj`` beside it, outside."""
    robot = tmp_path / "robot"
    (robot / "meshes").mkdir(parents=True)
    (robot / "meshes" / "inside.obj").write_text(INSIDE)
    (tmp_path / "secret.obj").write_text(SECRET)
    (tmp_path / "secret.png").write_bytes(b"\x89PNG-secret")
    src = Path(uos.load_robot("arai2dof").urdf_path)
    shutil.copy(src.with_suffix(".toml"), robot / "arm.toml")
    return tmp_path


def _write_urdf(site: Path, filename: str, *, element: str = "visual") -> Path:
    """arai2dof with a mesh named ``filename`` in link1's ``element`` (visual or collision), in ``site/robot``."""
    src = Path(uos.load_robot("arai2dof").urdf_path).read_text()
    mesh = (f'<{element} name="extra"><geometry><mesh filename="{filename}"/></geometry>'
            f'<material name="m"><color rgba="1 0 0 1"/></material></{element}>')
    text = src.replace('<visual name="link1_rod">', mesh + '\n    <visual name="link1_rod">', 1)
    assert mesh in text
    path = site / "robot" / "arm.urdf"
    path.write_text(text)
    return path


def _hostile(site: Path) -> dict[str, str]:
    outside = site / "secret.obj"
    (site / "robot" / "meshes" / "link.obj").symlink_to(outside)
    (site / "robot" / "pkg").mkdir()
    return {
        "dotdot": "../secret.obj",
        "dotdot_deep": "meshes/../../secret.obj",
        "absolute": str(outside),
        "file_uri": f"file://{outside}",
        "symlink": "meshes/link.obj",
        "package_dotdot": "package://../secret.obj",
        "package_dotdot_2": "package://../../secret.obj",
        "package_escape": "package://pkg/../../secret.obj",
        "other_scheme": "http://example.com/secret.obj",
        "model_scheme": "model://robot/secret.obj",
    }


CASES = ["dotdot", "dotdot_deep", "absolute", "file_uri", "symlink", "package_dotdot", "package_dotdot_2",
         "package_escape", "other_scheme", "model_scheme"]


@pytest.mark.parametrize("case", CASES)
def test_a_resource_outside_the_folder_is_refused_with_its_name_and_rule(site, case):
    name = _hostile(site)[case]
    urdf = _write_urdf(site, name)
    with pytest.raises(ResourcePathError) as info:
        check_urdf_resources(urdf, [str(urdf.parent)])
    e = info.value
    assert e.path == name and e.urdf == str(urdf)
    assert name in str(e) and ("inside" in e.rule or "scheme" in e.rule or "package" in e.rule)
    assert isinstance(e, ValueError) and isinstance(e, uos.UnderactuatedError)
    if e.resolved is not None:  # where it led: out of the folder
        assert not Path(e.resolved).is_relative_to((site / "robot").resolve())


@pytest.mark.parametrize("case", ["dotdot", "absolute", "symlink", "package_escape"])
def test_the_viewer_never_reads_an_outside_mesh(site, tmp_path, case):
    """The end to end probe: record_html of an arm whose URDF names an outside mesh raises, and writes nothing."""
    pytest.importorskip("meshcat")
    name = _hostile(site)[case]
    urdf = _write_urdf(site, name)
    robot = uos.load_robot(urdf)  # the dynamics never read meshes: loading works
    log = _short_log(robot)
    out = tmp_path / "view.html"
    with pytest.raises(ResourcePathError):
        record_html(robot, log, out)
    assert not out.exists()


def test_collision_meshes_and_textures_are_checked_too(site):
    urdf = _write_urdf(site, "../secret.obj", element="collision")
    with pytest.raises(ResourcePathError):
        check_urdf_resources(urdf, [str(urdf.parent)])
    text = _write_urdf(site, "meshes/inside.obj").read_text().replace(
        '<color rgba="1 0 0 1"/>', f'<texture filename="{site / "secret.png"}"/>', 1)
    urdf.write_text(text)
    with pytest.raises(ResourcePathError, match="secret.png"):
        check_urdf_resources(urdf, [str(urdf.parent)])


@pytest.mark.parametrize("name", ["meshes/inside.obj", "./meshes/inside.obj", "meshes/../meshes/inside.obj",
                                  "ABSOLUTE", "FILE_URI"])
def test_a_resource_inside_the_folder_is_read(site, tmp_path, name):
    inside = (site / "robot" / "meshes" / "inside.obj").resolve()
    name = {"ABSOLUTE": str(inside), "FILE_URI": f"file://{inside}"}.get(name, name)
    urdf = _write_urdf(site, name)
    assert check_urdf_resources(urdf, [str(urdf.parent)]) == [urdf.parent.resolve()]
    assert resolve_resource(name, urdf, [str(urdf.parent)]) == (inside, urdf.parent.resolve())
    pytest.importorskip("meshcat")
    robot = uos.load_robot(urdf)
    out = record_html(robot, _short_log(robot), tmp_path / "view.html")
    page = out.read_text()
    assert "a-mesh-inside-the-folder" in _decoded(page) and "the-secret-outside" not in _decoded(page)


def test_a_package_path_resolves_inside_its_package_folder(site):
    shop = site / "shop"
    (shop / "mypkg" / "meshes").mkdir(parents=True)
    (shop / "mypkg" / "meshes" / "part.obj").write_text(INSIDE)
    (shop / "other.obj").write_text(SECRET)  # in the package root, but outside the package's folder
    urdf = _write_urdf(site, "package://mypkg/meshes/part.obj")
    dirs = [str(urdf.parent), str(shop)]
    roots = check_urdf_resources(urdf, dirs)
    assert roots == [urdf.parent.resolve(), (shop / "mypkg").resolve()]
    for bad in ("package://mypkg/../other.obj", "package://mypkg/meshes/../../other.obj", "package:///other.obj",
                "package://nosuchpkg/../other.obj"):
        with pytest.raises(ResourcePathError):
            resolve_resource(bad, urdf, dirs)
    with pytest.raises(ResourcePathError, match="no package folder"):
        resolve_resource("package://mypkg/meshes/part.obj", urdf, [])


def test_a_collada_mesh_names_only_textures_inside_its_folder(site):
    meshes = site / "robot" / "meshes"
    (meshes / "skin.png").write_bytes(b"\x89PNG-inside")
    roots = [(site / "robot").resolve()]
    good = meshes / "good.dae"
    good.write_text(_dae("skin.png"))
    assert check_resource_file(good, roots) == good.resolve()
    for i, image in enumerate(["../../secret.png", str(site / "secret.png"), f"file://{site / 'secret.png'}"]):
        bad = meshes / f"bad{i}.dae"
        bad.write_text(_dae(image))
        with pytest.raises(ResourcePathError, match="texture"):
            check_resource_file(bad, roots)
    with pytest.raises(ResourcePathError, match="outside the allowed folders"):
        check_resource_file(site / "secret.obj", roots)


def test_example_robot_data_arms_read_their_installed_package():
    ur5 = uos.load_robot("ur5", passive=["elbow_joint"])
    roots = check_urdf_resources(ur5.urdf_path, ur5.package_dirs)
    assert roots[0] == Path(ur5.urdf_path).parent.resolve()
    assert [r.name for r in roots[1:]] == ["example-robot-data"]  # its package's folder, not the whole share/
    pytest.importorskip("meshcat")
    from underactuated_os.viz.scene import _build_visual_model

    model = _build_visual_model(ur5)
    assert model.ngeoms > 0
    assert all(Path(go.meshPath).resolve().is_relative_to(roots[1]) for go in model.geometryObjects)


# ---------------------------------------------------------------------------------------------- helpers
def _short_log(robot) -> uos.SimulationLog:
    coords = uos.Cartesian(robot, axes="xy")
    ctrl = uos.OperationalSpaceController(robot, coords, ["x"], uos.PIDGains.triple_pole(10.0))
    q0 = robot.configuration(np.array([0.5, 1.2]))
    return uos.simulate(robot, ctrl, q0, None, 0.02, reference=uos.Step(coords.value(q0)[:1]))


def _decoded(page: str) -> str:
    """The meshcat commands of an exported page, decoded (the meshes travel base64-encoded in msgpack)."""
    import base64
    import json
    import re

    payload = json.loads(re.search(r"var uosCommands = (\[.*?\]);", page, re.S).group(1))
    return "".join(base64.b64decode(c).decode("latin-1") for c in payload)
