"""The speed-report helpers (no timing is asserted here: speed lives in benchmarks/)."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.studies import bench


def test_step_case_runs_the_lean_law_and_the_floor():
    case = bench.control_step_case("arai2dof", uos.load_robot("arai2dof"))
    assert case.controller.fast is not None
    assert case.controller.fast(case.controller, case.q, case.v, case.x_des, None, None) is not None
    cmd = case.step()
    assert np.isfinite(cmd.tau).all() and cmd.measure > 0.05
    lu, piv, x, info = case.floor()
    assert info == 0 and np.isfinite(x).all()


def test_markdown_and_readme_block(tmp_path):
    rows = [{"robot": "arai2dof", "nv": 2, "r": 1, "baseline_us": 1.0, "step_us": 20.0, "ratio": 20.0,
             "floor_ratio": 2.8}]
    text = bench.markdown(rows, {"real_time_factor": 30.0}, {"arai2dof": 0.03}, {"arai2dof": 0.4}, 400.0,
                          {"real_time_factor": 60.0})
    assert "| arai2dof | 2 | 1 | 1.00 | 20.0 | 20.0 | 2.8 | 0.4 |" in text
    assert "30.0 x real time in Python" in text and "60.0 x with the compiled plant" in text
    readme = tmp_path / "README.md"
    readme.write_text("head\n<!-- bench:start -->\nSTALE ROWS\n<!-- bench:end -->\ntail\n")
    bench.update_readme(readme, text)
    out = readme.read_text()
    assert out.startswith("head\n<!-- bench:start -->\n| robot") and out.endswith("<!-- bench:end -->\ntail\n")
    assert "STALE" not in out
    (tmp_path / "bad.md").write_text("no block")
    with pytest.raises(ValueError, match="bench:start"):
        bench.update_readme(tmp_path / "bad.md", text)


@pytest.mark.parametrize("label", [*bench.BENCH_ROBOTS, "chain12"])
def test_benchmarked_steps_take_the_lean_path(label):
    """The benchmark must time the lean law, not a silent fall-back to the general path."""
    if label == "chain12":
        robot = uos.planar_chain(12, passive=["joint12"])
    else:
        src, passive = bench.BENCH_ROBOTS[label]
        robot = uos.load_robot(src, passive=passive)
    case = bench.control_step_case(label, robot)
    assert case.controller.fast(case.controller, case.q, case.v, case.x_des, None, None) is not None
