"""``ispace-viz figures``: every figure drawn headless is a real picture, its verdict follows from its
numbers, a claim that fails is still drawn (and says why), and start-up does not load matplotlib."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ispace_viz.figures import NAMES, figure_spec
from ispace_viz.figures.base import render
from tests.conftest import ROOT, run_cli


def test_every_figure_is_listed_once(figures_run):
    out, obj = figures_run
    assert [f["name"] for f in obj["figures"]] == list(NAMES)
    assert {"fig3_styles", "fig5_scan", "fig6_long_wall", "fig8_boundary_layer", "fig9_replays"} <= set(NAMES)
    for f in obj["figures"]:
        assert {"name", "png", "claim", "holds", "numbers"} <= set(f)
        assert isinstance(f["holds"], bool) and f["claim"]


@pytest.mark.parametrize("name", NAMES)
def test_figure_is_a_real_image(figures_run, by_name, name):
    """PNG ≥ 480×320, not blank (a good share of non-white pixels, in several colours); SVG and
    NAME.json written next to it, the JSON the same record as --json printed."""
    from matplotlib.image import imread

    f = by_name[name]
    png = Path(f["png"])
    assert png.parent == figures_run[0] and png.name == f"{name}.png"
    img = imread(png)
    h, w = img.shape[:2]
    assert w >= 480 and h >= 320, (w, h)
    rgb = img[..., :3]
    ink = np.any(rgb < 0.92, axis=-1)
    assert ink.mean() > 0.05, ink.mean()  # not a blank canvas
    colours = {tuple(c) for c in np.round(rgb[ink][::97] * 8).astype(int).tolist()}
    assert len(colours) >= 8  # drawings, not one flat fill
    svg = Path(f["svg"]).read_text(encoding="utf-8")
    assert "<svg" in svg and "</svg>" in svg and len(svg) > 10_000
    record = json.loads(Path(f["json"]).read_text(encoding="utf-8"))
    assert {k: record[k] for k in f} == f


@pytest.mark.parametrize("name", NAMES)
def test_holds_follows_from_the_numbers(by_name, name):
    f = by_name[name]
    holds, reason = figure_spec(name).judge(f["numbers"])
    assert holds == f["holds"] and reason == f["reason"]
    assert ("Holds." in f["caption"]) == holds and ("Does NOT hold: " + reason in f["caption"]) == (not holds)
    assert f["caption"].startswith("Paper: " + f["claim"])


#: Per figure: a change of its numbers that contradicts the claim (the verdict must flip to false).
BREAK = {
    "fig3_styles": lambda n: n["keep-right"].update(share_right=0.5),
    "fig5_scan": lambda n: n.update(max_hit_residual_m=0.05),
    "fig6_long_wall": lambda n: n["pbg-shared"].update(heading_variation_rad=n["vfb"]["heading_variation_rad"]),
    "fig8_boundary_layer": lambda n: n["hard"].update(zone_switches=2),
    "fig9_replays": lambda n: n["vfb"].update(mean_deviation=n["pbg"]["mean_deviation"] + 0.1),
}


@pytest.mark.parametrize("name", NAMES)
def test_a_contradicting_number_flips_the_verdict(by_name, name):
    numbers = copy.deepcopy(by_name[name]["numbers"])
    BREAK[name](numbers)
    holds, reason = figure_spec(name).judge(numbers)
    assert not holds and reason


@pytest.mark.parametrize("name", ["fig6_long_wall", "fig8_boundary_layer", "fig9_replays"])
def test_fig6_fig8_fig9_hold(by_name, name):
    assert by_name[name]["holds"], by_name[name]["reason"]


def test_a_claim_that_fails_is_still_drawn(tmp_path):
    """A figure whose claim does not hold: drawn all the same, holds false, the reason in its caption."""
    spec = figure_spec("fig5_scan")
    failing = replace(spec, name="fig5_failing", judge=lambda n: (False, "the scan was judged by a stricter rule"))
    r = render(failing, tmp_path, ROOT / "scenes")
    assert not r.holds and Path(r.png).stat().st_size > 20_000
    rec = json.loads(Path(r.json).read_text())
    assert rec["holds"] is False and "Does NOT hold: the scan was judged by a stricter rule" in rec["caption"]


def test_bad_only_is_one_line_exit_2(tmp_path):
    p = run_cli("figures", "--out", str(tmp_path), "--only", "fig7_nothing")
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "--only" in lines[0] and "fig7_nothing" in lines[0]


def test_start_up_does_not_import_matplotlib():
    code = ("import sys; from ispace_viz.cli import build_parser; build_parser(); "
            "import ispace_viz.figures; print('matplotlib' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert p.stdout.strip() == "False", p.stderr
