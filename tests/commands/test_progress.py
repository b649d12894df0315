"""The CLI's progress reporter: a rich bar on a terminal, plain lines elsewhere, silent when quiet."""

import io

from ispace_viz.commands.progress import ProgressReporter


def test_on_a_terminal_a_rich_bar_ends_at_100_percent():
    out = io.StringIO()
    with ProgressReporter("sweep", stream=out, force_terminal=True) as p:
        for k in range(11):
            p(k / 10, f"{10 - k} running")
    text = out.getvalue()
    assert "━" in text and "100.0%" in text and "0 running" in text and text.replace("\x1b[?25h", "").endswith("\n")  # left on screen


def test_off_a_terminal_one_line_per_step_or_per_new_message():
    out = io.StringIO()
    with ProgressReporter("sweep", stream=out, every=0.25) as p:
        for k in range(101):
            p(k / 100, f"{100 - k} running")
    lines = out.getvalue().splitlines()
    assert len(lines) == 5 and lines[-1].startswith("sweep [" + "#" * 30 + "] 100.0%")
    out = io.StringIO()
    with ProgressReporter("learn", stream=out, plain=lambda f, m, _s: f"[{100 * f:3.0f}%] {m}") as p:
        for frac, msg in ((0.1, "teach"), (0.2, "teach"), (0.5, "fit"), (1.0, "done")):
            p(frac, msg)
    assert out.getvalue().splitlines() == ["[ 10%] teach", "[ 50%] fit", "[100%] done"]


def test_quiet_prints_nothing():
    out = io.StringIO()
    for force in (True, False):
        with ProgressReporter("learn", enabled=False, stream=out, force_terminal=force) as p:
            p(0.5, "half")
            p(1.0, "done")
    assert out.getvalue() == ""


def test_off_a_terminal_a_phase_prints_one_line_per_stage():
    out = io.StringIO()
    stage = lambda m: m.partition(":")[0]  # noqa: E731
    with ProgressReporter("encounter", stream=out, phase=stage, plain=lambda f, m, _s: m) as p:
        for k in range(5):
            p(0.1 * k, f"observing: {k + 1}/5")
        for k in range(40, 0, -1):
            p(0.9 - k / 100, f"predict = none: {k} running")
        p(1.0, "done")
    assert out.getvalue().splitlines() == ["observing: 1/5", "predict = none: 40 running", "done"]
