"""Helpers of the batch tests: perturbed plants of one arm and the field-by-field comparison of two logs."""

from __future__ import annotations

import math

import numpy as np
import pytest

LOG_FIELDS = ("t", "q", "v", "tau", "p", "x_des", "xd_des", "error", "measure")


def perturbed(robot, rng, n: int, size: float = 0.3) -> list:
    """n plants of ``robot`` with masses, centres of mass, inertias and armature scaled by 1 +- ``size`` and extra
    viscous friction of up to 0.5 N m s/rad, all drawn from ``rng``.
    """
    nb = robot.model.njoints
    return [robot.perturbed(mass_scale=1 + size * rng.uniform(-1, 1, nb), com_scale=1 + size * rng.uniform(-1, 1, nb),
                            inertia_scale=1 + size * rng.uniform(-1, 1, nb),
                            armature_scale=1 + size * rng.uniform(-1, 1, robot.nv),
                            damping=robot.damping + rng.uniform(0.0, 0.5, robot.nv), name=f"p{k}")
            for k in range(n)]


def assert_same_log(a, b, tol: float = 1e-9) -> None:
    """Every sampled field within ``tol`` (absolute), flags, events (their values within ``tol``), meta and names
    equal.
    """
    for f in LOG_FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape, f
        np.testing.assert_allclose(x, y, rtol=0, atol=tol, err_msg=f)
    assert (a.mode == b.mode).all() and (a.brake == b.brake).all() and (a.saturated == b.saturated).all()
    assert len(a.events) == len(b.events)
    for ea, eb in zip(a.events, b.events, strict=True):
        assert ea.keys() == eb.keys()
        for key in ea:
            assert ea[key] == (pytest.approx(eb[key], abs=tol) if isinstance(eb[key], float) else eb[key]), key
    assert a.meta == b.meta
    assert a.component_names == b.component_names and a.active_components == b.active_components


def assert_close_records(a, b, path: str = "") -> None:
    """Nested records (dicts, lists, numbers) equal, their floats to 1e-9 (relative or absolute)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            assert_close_records(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_close_records(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9), (path, a, b)
    else:
        assert a == b, (path, a, b)
