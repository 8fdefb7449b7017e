"""``uos loop`` says so when the machine skipped many deadlines (the run still completes: overruns are allowed
until ``--max-overruns`` in a row)."""

from underactuated_os.cli.loop import skipped_warning


def test_many_skipped_deadlines_are_reported():
    line = skipped_warning({"periods": 1089, "skipped_deadlines": 411, "period_s": 0.002})
    assert line.startswith("warning: 411 of 1500 deadlines skipped (27 %)") and "2 ms" in line


def test_few_or_no_skipped_deadlines_are_quiet():
    assert skipped_warning({"periods": 1500, "skipped_deadlines": 0, "period_s": 0.002}) is None
    assert skipped_warning({"periods": 1425, "skipped_deadlines": 75, "period_s": 0.002}) is None
    assert skipped_warning({"periods": 0, "skipped_deadlines": 0, "period_s": 0.002}) is None
