"""Operation counts (issue 8, part 3): the closed forms are the instrumented algorithms' counts, the instrumented
algorithms compute the controller's torque, and ours is below the paper's count for eq. (11) everywhere in the table.
"""

from __future__ import annotations

import numpy as np
import pytest

from underactuated_os.cli.main import main as uos_main
from underactuated_os.controllers import square_system_torque
from underactuated_os.model import Terms
from underactuated_os.studies import opcount

CASES = [(n, r) for n in range(2, 13) for r in range(1, n)]


def _problem(n, r, seed):
    """Random well-conditioned inputs, with the active joints scattered among the passive ones."""
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, n))
    M = X @ X.T / n + np.eye(n)
    b = rng.standard_normal(n)
    J_x = rng.standard_normal((r, n)) + 2.0 * np.eye(r, n, k=int(rng.integers(0, n - r + 1)))
    bias_x = rng.standard_normal(r)
    xdd = rng.standard_normal(r)
    perm = rng.permutation(n)
    return M, b, J_x, bias_x, xdd, np.sort(perm[:r]), np.sort(perm[r:])


def _reference(M, b, J_x, bias_x, xdd, a, p):
    return square_system_torque(Terms(M=M, b=b, active_idx=a, passive_idx=p), J_x, bias_x, xdd)[0]


def _close(tau, ref):
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-9 * max(1.0, np.abs(ref).max()))


@pytest.mark.parametrize(("n", "r"), CASES)
def test_closed_forms_are_the_instrumented_counts_and_the_torque_is_the_controllers(n, r):
    args = _problem(n, r, seed=1000 * n + r)
    ref = _reference(*args)
    tau_lu, count_lu = opcount.instrumented_square_system_torque(*args)
    tau_fast, count_fast = opcount.instrumented_fast_torque(*args)
    assert count_lu == opcount.square_system_count(n, r)
    assert count_fast == opcount.fast_count(n, r)
    assert opcount.our_multiplications(n, r) == min(count_lu.total, count_fast.total) == count_fast.total
    _close(tau_lu, ref)
    _close(tau_fast, ref)
    _close(opcount.fast_torque(*args), ref)


@pytest.mark.parametrize("seed", range(20))
def test_torque_matches_on_more_random_inputs(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    r = int(rng.integers(1, n))
    args = _problem(n, r, seed=seed + 77)
    ref = _reference(*args)
    _close(opcount.instrumented_square_system_torque(*args)[0], ref)
    _close(opcount.instrumented_fast_torque(*args)[0], ref)
    _close(opcount.fast_torque(*args), ref)


@pytest.mark.parametrize(("n", "r"), [(7, 1), (7, 2), (7, 3), (8, 4), (6, 5)])
def test_every_output_split_is_exact_and_the_chosen_one_is_cheapest(n, r, monkeypatch):
    args = _problem(n, r, seed=5)
    ref = _reference(*args)
    best = opcount.fast_count(n, r).total
    chosen = opcount.back_substituted(n - r, r)
    totals = {}
    for j in range(n - r + 1):
        monkeypatch.setattr(opcount.algorithms, "back_substituted", lambda m, r_, j=j: j)
        tau, count = opcount.instrumented_fast_torque(*args)
        _close(tau, ref)
        totals[j] = count.total
    assert min(totals.values()) == best == totals[chosen]


def test_fully_actuated_arm_and_bad_indices():
    rng = np.random.default_rng(3)
    n = 4
    X = rng.standard_normal((n, n))
    M = X @ X.T + np.eye(n)
    b, bias, xdd = rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(n)
    J = rng.standard_normal((n, n)) + 3 * np.eye(n)
    a, p = np.arange(n), np.arange(0)
    expected = M @ np.linalg.solve(J, xdd - bias) + b  # fully actuated: tau = M J^-1 (xdd - Jdot v) + b
    _close(opcount.fast_torque(M, b, J, bias, xdd, a, p), expected)
    _close(opcount.instrumented_square_system_torque(M, b, J, bias, xdd, a, p)[0], expected)
    with pytest.raises(ValueError, match="partition"):
        opcount.fast_torque(M, b, J[:2], bias[:2], xdd[:2], [0, 1], [1, 2])


def test_counted_scalars_refuse_hidden_constants():
    counter = opcount.OpCounter()
    x, y = counter.wrap([2.0, 4.0])
    assert (x * y).value == 8.0 and (y / x).value == 2.0 and (x - y + x).value == 0.0 and (-x).value == -2.0
    assert counter.count() == opcount.OpCount(1, 1)
    for bad in (lambda: x * 2.0, lambda: 2.0 * x, lambda: x + 0, lambda: x / 1):
        with pytest.raises(TypeError):
            bad()
    with pytest.raises(TypeError, match="different counters"):
        x * opcount.OpCounter().wrap([1.0])[0]


@pytest.mark.parametrize("m", range(1, 8))
def test_gauss_jordan_inversion_costs_m_cubed(m):
    rng = np.random.default_rng(m)
    A = rng.standard_normal((m, m)) + 2 * m * np.eye(m)
    inv, count = opcount.counted_gauss_jordan_inverse(A)
    np.testing.assert_allclose(inv @ A, np.eye(m), atol=1e-12)
    assert count == opcount.OpCount(m**3 - m, m)
    assert count.total == opcount.paper_inversion_multiplications(m)


@pytest.mark.parametrize("n", range(2, 30))
def test_paper_polynomial_for_one_passive_joint(n):
    assert opcount.paper_multiplications(n, n - 1) == 6 * n**2 + 2


def test_paper_polynomial_is_the_stated_one():
    for n, r in CASES:
        m = n - r
        assert opcount.paper_multiplications(n, r) == n * m * m + 7 * n * n - 3 * n * r + 2 * r * r


def test_ours_is_strictly_below_the_papers_total_everywhere_in_the_table():
    rows = opcount.table(12)
    assert [(w.n, w.r) for w in rows] == CASES
    for w in rows:
        assert w.paper_total == w.paper_polynomial + w.paper_inversion
        assert w.ours == opcount.our_multiplications(w.n, w.r) <= w.square_system
        assert w.ratio == pytest.approx(w.ours / w.paper_total)
    failing = [(w.n, w.r, w.ours, w.paper_total, w.ours - w.paper_total) for w in rows if w.ours >= w.paper_total]
    assert not failing, f"(n, r, ours, paper total, excess) where ours is not below the paper: {failing}"


def test_table_markdown_cli_and_plot(tmp_path, capsys):
    rows = opcount.table(4)
    text = opcount.format_table(rows)
    lines = text.strip().splitlines()
    assert len(lines) == 2 + len(rows) and lines[0].startswith("| n | r | ours")
    assert lines[2] == "| 2 | 1 | 8 | 26 | 1 | 27 | 0.296 | 8 |"
    assert uos_main(["opcount", "--table", "--n-max", "4"]) == 0
    assert capsys.readouterr().out == text
    png, md = tmp_path / "c.png", tmp_path / "c.md"
    assert uos_main(["opcount", "--plot", str(png), "--markdown", str(md), "--n-max", "5"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert md.read_text().endswith(opcount.format_table(opcount.table(5)))
    assert capsys.readouterr().out == ""
