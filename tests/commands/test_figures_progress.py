"""``ispace-viz figures``' progress: one line per figure off a terminal, a rich bar through each
figure's stages on one, both on stderr; ``--json`` alone on stdout."""

from __future__ import annotations

import json

import pytest

from tests.conftest import run_cli

pytestmark = pytest.mark.slow  # ispace-viz in a subprocess (tests/conftest.py, rule 2)

ONLY = ("--only", "fig5_scan", "fig8_boundary_layer")


def test_off_a_terminal_one_line_per_figure(tmp_path):
    r = run_cli("figures", "--out", str(tmp_path), *ONLY)
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == ["[1/2] fig5_scan …", "[2/2] fig8_boundary_layer …"]
    assert r.stdout.splitlines()[-1].startswith("2 figures in ")


def test_on_a_terminal_a_bar_through_the_stages_and_json_alone_on_stdout(tmp_path):
    r = run_cli("figures", "--out", str(tmp_path), *ONLY, "--json", env={"TTY_COMPATIBLE": "1"})
    assert r.returncode == 0, r.stderr
    assert "━" in r.stderr and "fig8_boundary_layer: δ = 0 m" in r.stderr and "drawing" in r.stderr
    assert "100.0% 2 figures" in r.stderr.replace("\x1b[0m", "")
    assert [f["name"] for f in json.loads(r.stdout)["figures"]] == ["fig5_scan", "fig8_boundary_layer"]
