"""The paper's reproduction (studies/paper, the main job behind ``make demo``): every plot and entry, and the
numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from underactuated_os.studies.paper.experiments import EXPERIMENTS, all_keys


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    lines: list[str] = []
    from underactuated_os.studies.paper.experiments import reproduce

    summary = reproduce(out, progress=lines.append)
    return out, summary, lines


def test_reproduce_writes_every_plot_and_entry(reproduction):
    out, summary, lines = reproduction
    # one progress line per experiment: Fig. 6-8 and payloads, Fig. 9, point-to-point, five path runs, two planar3
    # runs with two passive joints, the vertical2 pair
    assert len(lines) == len(all_keys())
    on_disk = json.loads((out / "summary.json").read_text())
    paths = {"fig10a", "fig10b", "fig11a", "fig11b", "fig12", "vertical2_below", "vertical2_above", "planar3_line",
             "planar3_arc"}
    assert set(on_disk["experiments"]) == {"fig6a", "fig6b", "fig7a", "fig7b", "fig8", "payload6a", "payload6b",
                                           "fig9", "p2p"} | paths
    md = (out / "summary.md").read_text()
    for key, e in on_disk["experiments"].items():
        if key != "fig9":  # every run has its self-contained 3-D playback beside its plot
            assert e["html"] == f"{key}.html" and (out / e["html"]).stat().st_size > 100_000, key
    for key in paths:
        e = on_disk["experiments"][key]
        assert (out / e["plot"]).stat().st_size > 10_000 and (out / f"{key}.npz").exists()
        assert f"`{key}`" in md and "max_deviation_m" in e
    assert on_disk["experiments"]["fig10a"]["paper_max_deviation_m"] == 0.29e-3
    assert on_disk["experiments"]["fig10b"]["paper_max_deviation_m"] == 0.72e-3
    assert "0.29 mm" in md and "0.72 mm" in md
    for key in ("fig9", "p2p"):
        assert (out / on_disk["experiments"][key]["plot"]).stat().st_size > 10_000
        assert f"({key}.png)" in md
    for key, e in on_disk["experiments"].items():
        if key in ("fig9", "p2p") or key in paths:
            continue
        for field in ("steady_error_m", "max_error_m", "settling_time_s", "peak_torque_Nm", "plot",
                      "paper_steady_error_m"):
            assert field in e, (key, field)
        assert (out / e["plot"]).stat().st_size > 10_000
        assert (out / f"{key}.npz").exists() and (out / f"{key}.csv").exists()
        assert f"`{key}`" in md
    assert on_disk["pole_rad_s"] == 10.0
    paper = {k: e["paper_steady_error_m"] for k, e in on_disk["experiments"].items()}
    assert paper["fig6a"] == 0.14e-3 and paper["fig6b"] == 0.08e-3
    assert paper["payload6a"] == 0.24e-3 and paper["payload6b"] == 0.18e-3
    assert "0.14 mm" in md


def test_reproduce_numbers(reproduction):
    _, summary, _ = reproduction
    e = summary["experiments"]
    assert e["fig6a"]["steady_error_m"] < 1e-6 and e["fig6b"]["steady_error_m"] < 1e-6
    assert e["fig7a"]["steady_error_m"] < 1e-6 and e["fig7b"]["steady_error_m"] < 1e-6
    assert e["payload6a"]["steady_error_m"] < 1e-4 and e["payload6b"]["steady_error_m"] < 1e-4
    assert e["payload6a"]["passive_deviation_from_nominal_m"] > 1e-3
    for k in EXPERIMENTS:
        assert np.isfinite(e[k]["peak_torque_Nm"]) and e[k]["min_singularity_measure"] > 0.01
    assert e["fig9"]["shared_fraction_of_singular_cells"] < 0.05  # the two singular sets do not coincide
    assert e["p2p"]["final_tip_error_m"] < 1e-4 and e["p2p"]["final_max_speed_rad_s"] < 1e-6
    assert e["fig10a"]["max_deviation_m"] < 0.05e-3 and e["fig10b"]["max_deviation_m"] < 0.05e-3
    assert not e["vertical2_below"]["reached_end"] and e["vertical2_above"]["reached_end"]


def test_hardware_like_budget_beside_the_paper(reproduction):
    """The main job's hardware-like runs: each with its budget, within 3x of the paper's number or listed with why."""
    from underactuated_os.studies.paper.budget import BUDGET_KEYS
    from underactuated_os.studies.paper.hardware_like import ASSUMPTIONS

    tmp_path, _, _ = reproduction
    summary = json.loads((tmp_path / "summary.json").read_text())
    hw = summary["hardware_like"]
    assert set(hw["experiments"]) == set(BUDGET_KEYS)
    assert hw["friction_compensation"] is None and hw["assumptions"] == ASSUMPTIONS.to_json()
    for key, e in hw["experiments"].items():
        assert e["budget"] and "encoders" in e["budget"] and (tmp_path / e["plot"]).stat().st_size > 10_000
        assert e["all"]["measured_m"] > 1e-6  # far above the nominal runs' 1e-7 mm
        inside = 1 / 3 <= e["all"]["measured_m"] / e["paper_m"] <= 3  # every entry, under the 3 s step runs
        assert inside and e["within_factor_3"], (key, e["ratio_to_paper"])
    md = (tmp_path / "summary.md").read_text()
    assert "Hardware-like runs and their error budget" in md and "0.14 mm" in md and "0.72 mm" in md
    assert "were picked, after a search, inside the region" in md  # the match was chosen for, and it says so
    assert (tmp_path / hw["budget_plot"]).stat().st_size > 10_000
