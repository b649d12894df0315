"""``ispace-viz encounter``'s output: a progress line per stage off a terminal (none silent for a
minute), a rich bar on one, both on stderr; a table of the modes and the habit guesses in words on
stdout (no Python reprs), or pure JSON with ``--json``."""

from __future__ import annotations

import json

import pytest

from ispace_viz.commands.encounter import format_guesses
from ispace_viz.commands.tables import WIDTH
from tests.conftest import run_cli, scene_path

pytestmark = pytest.mark.slow  # ispace-viz in a subprocess (tests/conftest.py, rule 2)

SCENE = str(scene_path("fig4_two_walkers"))
STAGES = ("observing the walkers", "predict = none", "predict = default", "predict = habit", "done")


def test_off_a_terminal_one_progress_line_per_stage_and_a_readable_report():
    r = run_cli("encounter", SCENE, "--trials", "1")
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == len(STAGES) and "\x1b" not in r.stderr and "\r" not in r.stderr, lines
    for line, stage in zip(lines, STAGES, strict=True):
        assert line.startswith("encounter ") and stage in line
    out = r.stdout
    assert "{" not in out and "'" not in out  # no dict repr
    assert "fig4_two_walkers: 1 trials" in out and "learned habit = true habit for " in out
    assert "keep-left (1 walker): 1 guessed keep-left" in out
    assert max(map(len, out.splitlines())) <= WIDTH
    rows = [ln.split()[0] for ln in out.splitlines() if ln.split() and ln.split()[0] in ("none", "default", "habit")]
    # one row per mode in each table (the encounter table, then the crowd-navigation metrics)
    assert rows[:3] == ["none", "default", "habit"] and len(rows) % 3 == 0 and set(rows) == {"none", "default", "habit"}


def test_on_a_terminal_a_bar_on_stderr_and_json_alone_on_stdout():
    r = run_cli("encounter", SCENE, "--trials", "1", "--json", env={"TTY_COMPATIBLE": "1"})
    assert r.returncode == 0, r.stderr
    assert "━" in r.stderr and "100" in r.stderr and "predict = habit" in r.stderr
    out = json.loads(r.stdout)  # the whole of stdout: one object
    assert out["trials"] == 1 and set(out["habit_guesses"]) == {"keep-left"}


def test_habit_guesses_in_words():
    guesses = {"keep-left": {"far": 2, "close": 0, "keep-right": 0, "keep-left": 17},
               "far": {"far": 0, "close": 1, "keep-right": 0, "keep-left": 0}}
    lines = format_guesses({"habit_accuracy": 17 / 20, "habit_guesses": guesses})
    assert lines == ["learned habit = true habit for 17 of 20 walkers (85%)",
                     "  keep-left (19 walkers): 17 guessed keep-left, 2 guessed far",
                     "  far (1 walker): 1 guessed close"]
