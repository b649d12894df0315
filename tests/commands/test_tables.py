"""The CLI's rich tables are plain text: a header, a rule, aligned columns, no colour codes; and every
table report the CLI prints fits 100 columns (learn, learn --teacher all, study here; encounter in
test_encounter_progress.py)."""

import pytest

from ispace_viz.commands.tables import WIDTH, table, width, wrap
from tests.conftest import run_cli, scene_path
from tests.study.tiny import tiny_study

pytestmark = pytest.mark.slow  # ispace-viz in a subprocess (tests/conftest.py, rule 2)


def test_table_is_plain_aligned_text():
    text = table(["", "teacher", "PBG"], [["mean deviation m", "0", "0.008"], ["goal reached", "20.4 s", "-"]])
    lines = text.splitlines()
    assert "\x1b" not in text and lines[0].split() == ["teacher", "PBG"] and set(lines[1]) == {"─"}
    assert lines[2].startswith("mean deviation m") and lines[3].startswith("goal reached")
    ends = {len(line) for line in (lines[0], lines[2], lines[3])}
    assert len(ends) == 1  # right-aligned numbers end in the same column
    assert all(line == line.rstrip() for line in lines)


def test_two_line_heads_and_wrapped_lines():
    text = table(["predict", "time to goal s\nmedian"], [["none", "20.6"]])
    lines = text.splitlines()
    assert lines[0].split() == ["time", "to", "goal", "s"] and lines[1].split() == ["predict", "median"]
    assert width(text) == len("predict   time to goal s")
    long = "timings  " + ", ".join(f"stage {k} {k / 10:.2f} s" for k in range(30))
    folded = wrap(long, 9).splitlines()
    assert len(folded) > 1 and width("\n".join(folded)) <= WIDTH
    assert all(line.startswith(" " * 9) and not line.startswith(" " * 10) for line in folded[1:])
    assert " ".join(w for line in folded for w in line.split()) == " ".join(long.split())


def fits(stdout: str) -> None:
    too_wide = [line for line in stdout.splitlines() if len(line) > WIDTH]
    assert not too_wide, "\n".join(too_wide)


@pytest.mark.parametrize("extra", [(), ("--teacher", "all")], ids=["one teacher", "all teachers"])
def test_learn_reports_fit_with_every_model(extra):
    r = run_cli("learn", str(scene_path("symmetric_pair")), "--starts", "1", "--models", "pbg,pbg-shared,vfb",
                "--quiet", *extra)
    assert r.returncode == 0, r.stderr
    fits(r.stdout)
    assert "PBG-shared" in r.stdout and "timings" in r.stdout
    if extra:
        for row in ("test angle error °", "mean deviation m", "goal reached / zone"):
            assert r.stdout.count(row) == 5  # one per teacher


@pytest.mark.parametrize("vary", ['"field.boundary_layer" = [0.0, 0.3]',
                                  '"field.boundary_layer" = [0.0, 0.3]\n"controller.barrier_rate" = [1.0, 2.0]'],
                         ids=["one key", "two keys"])
def test_study_report_fits(tmp_path, vary):
    text = tiny_study("wide", count=1, seed=5, duration_s=8.0).replace('"field.boundary_layer" = [0.0, 0.3]', vary)
    study = tmp_path / "wide.toml"
    study.write_text(text)
    r = run_cli("study", str(study), "--scheduler", "local", "--quiet")
    assert r.returncode == 0, r.stderr
    fits(r.stdout)
    if "barrier_rate" in vary:  # too wide for a column per key: the sets are numbered above the table
        assert "parameter sets:" in r.stdout and "#4  field.boundary_layer = 0.3, controller.barrier_rate = 2.0" in r.stdout
    else:
        assert "boundary_layer" in r.stdout.splitlines()[2] and "parameter sets:" not in r.stdout
