"""The default camera of a scene (viz/camera.py)."""

from __future__ import annotations

import numpy as np
import pytest

umsgpack = pytest.importorskip("umsgpack")
pytest.importorskip("meshcat")

from underactuated_os.viz import default_camera  # noqa: E402


def test_default_camera_frames_a_planar_arm(arai):
    centre, eye = default_camera(arai)
    assert np.allclose(centre, 0)
    d = np.linalg.norm(eye)
    elevation = np.degrees(np.arcsin(eye[2] / d))
    assert 35 < elevation < 65  # above, at an angle
    # the 0.6 m workspace sphere fits in the 75 degree vertical field of view
    assert arai.reach() / d < np.sin(np.radians(75 / 2))
