"""Rows to CSV columns and to the outcome-share figure."""

from __future__ import annotations

import pytest

from ispace_viz.study.output import ROW_KEYS, flat_rows, plot_rows, write_rows


def _row(law: str, delta: float, reached: float) -> dict:
    return {"params": {"controller.law": law, "field.boundary_layer": delta, "obstacle.0.axes": [1.0, 0.5]},
            "scenes": 2, "starts": 10, "reached_share": reached, "entered_share": 0.0,
            "left_room_share": 0.0, "timeout_share": 1.0 - reached, "time_to_goal_median": None if reached == 0 else 9.5,
            "detour_median": None if reached == 0 else 1.02, "detour_max": None if reached == 0 else 1.3,
            "min_clearance": 0.25}


ROWS = [_row(law, d, r) for law in ("saturated", "paper") for d, r in ((0.0, 0.5), (0.3, 1.0))]


def test_flat_rows_one_column_per_varied_key_then_the_outcomes(tmp_path):
    cols, recs = flat_rows(ROWS)
    assert cols == ["controller.law", "field.boundary_layer", "obstacle.0.axes", *ROW_KEYS]
    assert recs[1]["obstacle.0.axes"] == "[1.0, 0.5]" and recs[1]["field.boundary_layer"] == 0.3
    write_rows(str(tmp_path / "r.csv"), ROWS)
    lines = (tmp_path / "r.csv").read_text(encoding="utf-8").splitlines()
    assert lines[0] == ",".join(cols) and len(lines) == 5
    assert lines[1].startswith('saturated,0.0,"[1.0, 0.5]",2,10,0.5,')


@pytest.mark.slow
def test_plot_writes_the_figure_in_the_named_format(tmp_path):
    fig = plot_rows(str(tmp_path / "s.png"), "study", ROWS)
    plot_rows(str(tmp_path / "s.pdf"), "study", ROWS)
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG" and (tmp_path / "s.pdf").read_bytes()[:4] == b"%PDF"
    axes = fig.axes
    assert [a.get_title() for a in axes] == ["reached share", "entered share", "left room share", "timeout share"]
    # x = the first key with more than one value (the law, categorical); one line per δ
    reached = axes[0]
    assert [t.get_text() for t in axes[2].get_xticklabels()] == ["saturated", "paper"]
    lines = {ln.get_label(): ln for ln in reached.get_lines()}
    assert set(lines) == {"field.boundary_layer = 0.0",
                          "field.boundary_layer = 0.3"}
    assert list(lines["field.boundary_layer = 0.0"].get_ydata()) == [0.5, 0.5]
    assert list(axes[3].get_lines()[1].get_ydata()) == [0.0, 0.0]
