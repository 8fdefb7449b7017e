"""The controllability advisor: candidate sets, batched measures, the posture search, the CLI, the error's sets."""

from __future__ import annotations

import time

import numpy as np
import pytest
from support.robots import get_robot

import underactuated_os as uos
from underactuated_os.advisor import SetPool, joint_box
from underactuated_os.singularity import batched_measures, singularity_measures

SPATIAL4 = """<?xml version="1.0"?>
<robot name="spatial4">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0 0"/><mass value="1.5"/>
    <inertia ixx="0.002" iyy="0.012" izz="0.012" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.12 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" iyy="0.006" izz="0.006" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.05 0 0"/><mass value="0.4"/>
    <inertia ixx="0.0004" iyy="0.0006" izz="0.0006" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.1" upper="3.1" effort="50" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="50" velocity="5"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.25 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="50" velocity="5"/></joint>
  <joint name="tipj" type="fixed"><parent link="l4"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def spatial4(tmp_path_factory):
    path = tmp_path_factory.mktemp("spatial4") / "spatial4.urdf"
    path.write_text(SPATIAL4)
    return uos.load_robot(str(path), passive=["j3"], tip="tip")


@pytest.fixture(scope="module")
def ur10_elbow():
    return uos.load_robot("ur10", passive=["elbow_joint"])


def _check_choices(robot, advice, k=None):
    """Every listed choice: its measure is dynamic_singularity's at its posture, within the joint box."""
    lo, hi = joint_box(robot)
    for c in advice.choices[:k]:
        assert c.measure == pytest.approx(uos.dynamic_singularity(robot, c.coords, list(c.components), c.q),
                                          abs=1e-9)
        assert tuple(c.coords.names) == c.components
        assert np.all(c.angles >= lo - 1e-12) and np.all(c.angles <= hi + 1e-12)
        assert c.margin <= min(c.measure, c.kinematic) + 1e-12  # the centre is one of the samples


# ----------------------------------------------------------------------------- batched measures
@pytest.mark.parametrize("r, n", [(1, 2), (2, 3), (3, 4), (4, 7), (5, 7)])
def test_batched_measures_equal_the_per_point_ones(r, n):
    rng = np.random.default_rng(r * 10 + n)
    J = rng.normal(size=(40, r, n))
    M = rng.normal(size=(40, n - r, n))
    scale = rng.uniform(0.5, 2.0, size=r)
    for row_scale in (None, scale):
        kin, dyn = batched_measures(J, M, row_scale)
        for k in range(40):
            k1, d1 = singularity_measures(J[k], M[k], row_scale)
            assert kin[k] == pytest.approx(k1, abs=1e-9)
            assert dyn[k] == pytest.approx(d1, abs=1e-9)


def test_pool_measures_match_the_closed_form_of_arai2dof(arai):
    """One motor on joint 1, joint 2 passive: with joint1 active N = e2 and mu = |M22| / |M_2.|; with r active
    (r depends on theta2 only) N = e1 and mu = |M21| / |M_2.|."""
    pool = SetPool(arai)
    labels = [s.components for s in pool.sets]
    rng = np.random.default_rng(3)
    A = rng.uniform(-np.pi, np.pi, size=(50, 2))
    A[:, 1] = np.where(np.abs(A[:, 1]) < 0.05, 0.3, A[:, 1])  # r = 0 (polar undefined) at theta2 = +-pi only
    _, dyn = pool.at(A)
    for a, d in zip(A, dyn, strict=True):
        M = arai.terms(a, np.zeros(2)).M
        row = np.linalg.norm(M[1])
        assert d[labels.index(("joint1",))] == pytest.approx(abs(M[1, 1]) / row, abs=1e-12)
        assert d[labels.index(("r",))] == pytest.approx(abs(M[1, 0]) / row, abs=1e-12)


# ----------------------------------------------------------------------------- candidate sets
def test_candidate_sets_of_the_horizontal_arm(arai):
    sets = uos.candidate_sets(arai)
    # the horizontal arm's tip never moves along z; it is planar about joint 1, so polar r, phi are offered
    assert [s.components for s in sets] == [("x",), ("y",), ("r",), ("phi",), ("joint1",)]
    assert {s.family for s in sets} == {"cartesian", "polar", "joints"}


def test_candidate_sets_of_a_spatial_arm(ur10_elbow):
    sets = uos.candidate_sets(ur10_elbow)
    r = ur10_elbow.n_active
    assert all(len(s.components) == r for s in sets)
    assert len({s.components for s in sets}) == len(sets)
    assert sets[0].tip == ("x", "y", "z") and all(s.family != "polar" for s in sets)  # not planar
    assert all(j in ur10_elbow.active_joints for s in sets for j in s.joints)
    # C(5, 2) with x, y, z; 3 * C(5, 3) with two axes; 3 * C(5, 4) with one; C(5, 5) with none
    assert len(sets) == 10 + 30 + 15 + 1


def test_subset_coordinates_are_the_rows_of_the_full_ones(arai):
    phi = [s for s in uos.candidate_sets(arai) if s.components == ("phi",)][0].coordinates(arai)
    full = uos.Polar(arai)
    q, v = np.array([0.3, 1.1]), np.array([0.7, -0.4])
    a, b = phi.evaluate(q, v), full.evaluate(q, v)
    np.testing.assert_array_equal(a.value, b.value[[1]])
    np.testing.assert_array_equal(a.jacobian, b.jacobian[[1]])
    np.testing.assert_array_equal(a.bias, b.bias[[1]])
    assert phi.error(np.array([np.pi - 0.1]), np.array([-np.pi + 0.1]))[0] == pytest.approx(-0.2)  # wraps


# ----------------------------------------------------------------------------- the search
def test_advice_on_the_paper_arm_is_the_per_point_measure_and_deterministic(arai):
    a = uos.advise(arai, seed=4)
    _check_choices(arai, a)
    assert {c.components for c in a} == {("x",), ("y",), ("r",), ("phi",), ("joint1",)}
    b = uos.advise(arai, seed=4)
    assert [c.components for c in a] == [c.components for c in b]
    for ca, cb in zip(a, b, strict=True):
        np.testing.assert_array_equal(ca.q, cb.q)
        assert ca.margin == cb.margin
    other = uos.advise(arai, seed=5)
    assert any(not np.array_equal(ca.q, co.q) for ca, co in zip(a, other, strict=False))
    # a horizontal arm: gravity loads no joint, the score is the margin
    assert all(c.passive_load == 0.0 and c.score == c.margin for c in a)
    # the tip sets rank first (every margin is acceptable here), the joint-only set last
    assert a.choices[-1].components == ("joint1",) and a.best.margin > 0.5


def test_margin_is_the_worst_measure_over_the_ball(arai):
    """Recompute the margin of the best choice from its own samples, point by point."""
    from underactuated_os.advisor.search import _ball

    radius = 0.2
    a = uos.advise(arai, radius_rad=radius, seed=1)
    best = a.best
    rng = np.random.default_rng(1)
    offsets = _ball(arai.nv, radius, arai.nv, rng)  # the first draw of the same seed: the advisor's offsets
    lo, hi = joint_box(arai)
    worst = np.inf
    zero = np.zeros(arai.nv)
    rows = best.coords.index(list(best.components))
    scale = uos.singularity.typical_row_scale(best.coords, rows)
    for d in offsets:
        q = np.clip(best.angles + d, lo, hi)
        J = best.coords.evaluate(q, zero).jacobian[rows]
        k, m = singularity_measures(J, arai.terms(q, zero).M_p, scale)
        worst = min(worst, k, m)
    # the pool scales the rows by their largest norm over the same seeded samples as typical_row_scale
    assert best.margin == pytest.approx(worst, abs=1e-9)
    assert best.margin <= best.measure


def test_regular_posture_for_ur10_with_the_elbow_passive(ur10_elbow):
    t0 = time.perf_counter()
    a = uos.advise(ur10_elbow)
    assert time.perf_counter() - t0 < 10.0
    _check_choices(ur10_elbow, a, k=5)
    best = a.best
    assert best.set.tip == ("x", "y", "z")
    assert best.margin > 0.05 and best.passive_load < 0.05  # regular over the ball, the elbow nearly balanced
    # the elbow's gravity torque there, independently: small compared with the worst over the joint box
    g = ur10_elbow.terms(best.q, np.zeros(ur10_elbow.nv)).b_p
    assert abs(g[0]) < 0.1 * 9.81 * 15.0


def test_regular_posture_for_a_four_joint_spatial_arm(spatial4):
    a = uos.advise(spatial4)
    _check_choices(spatial4, a)
    assert a.best.score > 0.05
    assert len(a.best.components) == 3


def test_seven_joint_arm_well_under_ten_seconds():
    robot = get_robot("panda")
    t0 = time.perf_counter()
    a = uos.advise(robot)
    elapsed = time.perf_counter() - t0
    assert elapsed < 5.0, elapsed
    _check_choices(robot, a, k=3)
    assert a.best.score > 0.05


def test_table_and_plot(arai, tmp_path):
    a = uos.advise(arai)
    text = a.table(top=3)
    assert "active components" in text and "margin" in text
    assert len([ln for ln in text.splitlines() if ln[:2].strip().isdigit()]) == 3
    path = a.plot(tmp_path / "advice.png")
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400
    assert img[..., :3].std() > 0.05  # not a blank figure


def test_bad_radius_is_a_typed_error(arai):
    with pytest.raises(ValueError, match="radius_rad"):
        uos.advise(arai, radius_rad=-1.0)


# ----------------------------------------------------------------------------- the error names the regular sets
def test_dynamic_singularity_error_lists_the_regular_sets():
    robot = get_robot("vertical2")
    coords = uos.Cartesian(robot, axes="xz")
    ctrl = uos.OperationalSpaceController(robot, coords, ["x"], uos.PIDGains.triple_pole(10.0))
    q0 = np.full(2, 0.4)
    x0 = coords.value(q0)[:1]
    with pytest.raises(uos.DynamicSingularityError) as info:
        uos.simulate(robot, ctrl, q0, None, 2.0, reference=uos.MinimumJerk(x0, x0 + 0.01, 0.5))
    e = info.value
    assert e.regular and len(e.regular) == len(e.regular_measures)
    assert ("x",) not in e.regular
    assert "regular at this state" in str(e)
    for comps, m in zip(e.regular, e.regular_measures, strict=True):
        cs = next(s for s in uos.candidate_sets(robot) if s.components == comps)
        independent = uos.dynamic_singularity(robot, cs.coordinates(robot), list(comps), e.q)
        assert independent == pytest.approx(m, abs=1e-9) and independent >= ctrl.singularity_threshold
        assert "[" + ", ".join(comps) + "]" in str(e)


def test_regular_sets_at_one_configuration(arai):
    q = np.array([0.2, 1.2])
    listed = uos.regular_sets(arai, q)
    by_name = dict(listed)
    for s in uos.candidate_sets(arai):
        m = uos.dynamic_singularity(arai, s.coordinates(arai), list(s.components), q)
        assert (s.components in by_name) == (m >= 1e-2)


# ----------------------------------------------------------------------------- the command line
def test_cli_advise(tmp_path, capsys):
    from underactuated_os.cli.main import main

    png = tmp_path / "a.png"
    assert main(["advise", "arai2dof", "--top", "3", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "active components" in out and "best: active" in out and png.exists()


def test_cli_simulate_uses_the_advisor(tmp_path, capsys, spatial4):
    from underactuated_os.cli.main import main

    assert main(["simulate", str(spatial4.urdf_path), "--passive", "j3", "--tip", "tip", "--duration", "2",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "advisor's choice" in out
    log = uos.SimulationLog.load(tmp_path / "simulate.npz")
    assert np.abs(log.error[-1]).max() < 1e-4
