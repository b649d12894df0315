"""Regenerate the README's example outputs and tables from real runs (so they cannot drift).

Usage: python scripts/docs_numbers.py [--only NAME ...] [--check] [--list]

The README holds generated blocks between two markers::

    <!-- docs-numbers: NAME -->
    …generated text…
    <!-- /docs-numbers: NAME -->

Each NAME is one entry of :data:`BLOCKS`: a command run here (this checkout, ``python -m
ispace_viz``, a script or the README's Python API example) and how its output becomes Markdown.
``--check`` rewrites nothing and exits 1 if a block differs from a fresh run in anything but its
timing lines (tests/test_docs.py runs ``--check`` on a sample). Every timing a block writes comes
with the machine (cores, CPU model), the load average before and after it and the UTC time
(:func:`measured_on`), so a number taken under load says so. Blocks marked ``on_request`` (the
whole test suite: half an hour) run only when named with ``--only``; a run that changes the numbers
changes the file, which is the point.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: Lines that carry a wall-clock figure (they differ on every machine and run): never compared.
TIMING = re.compile(r"steps/s|\bs CPU\b|timings|fit s|replay s|load average")


def machine() -> str:
    """This machine in a few words: ``2 cores, Intel(R) Xeon(R) CPU @ 2.20GHz``."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {model}"


def _load() -> float:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


@dataclass(frozen=True)
class Timed:
    """One measured command: its stdout, wall-clock seconds and the 1-min load average around it."""

    out: str
    seconds: float
    load_before: float
    load_after: float
    at: datetime

    def measured_on(self) -> str:
        """Where and under what load: ``2026-12-21 23:10 UTC on 2 cores, <CPU>, load average 3.1 → 3.4``."""
        return (f"{self.at:%Y-%m-%d %H:%M} UTC on {machine()}, load average {self.load_before:.1f} → "
                f"{self.load_after:.1f}")


def _timed(*args: str, cwd: Path = ROOT) -> Timed:
    """Run ``python ARGS`` against this checkout; stop the script on a failure (its stderr)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    at, before, t0 = datetime.now(UTC), _load(), time.perf_counter()
    res = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=7200)
    seconds = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"docs_numbers: {' '.join(args)} failed:\n{(res.stderr or res.stdout).strip()[-3000:]}")
    return Timed(res.stdout, seconds, before, _load(), at)


def _python(*args: str) -> str:
    return _timed(*args).out


def _cli_block(*args: str) -> Callable[[], str]:
    def make() -> str:
        run = _timed("-m", "ispace_viz", *args)
        return ("```\n$ ispace-viz " + " ".join(args) + "\n" + run.out.rstrip("\n") + "\n```\n"
                f"(timings measured {run.measured_on()})")
    return make


@functools.cache
def _learn_fig9() -> Timed:
    """One ``learn scenes/paper_fig9.toml`` run: its table and its wall clock are two blocks."""
    return _timed("-m", "ispace_viz", "learn", "scenes/paper_fig9.toml", "--quiet")


def _learn_time() -> str:
    run = _learn_fig9()
    return f"{run.seconds:.1f} s wall clock, measured {run.measured_on()}"


def _learn_table() -> str:
    out = _learn_fig9().out
    lines = out.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.strip().startswith("teacher") and "VFB" in ln)
    end = next(i for i, ln in enumerate(lines) if ln.startswith("held-out") or not ln.strip() and i > start + 2)
    return "```\n" + "\n".join(lines[start:end]).rstrip() + "\n```"


def _wall_sweeps() -> str:
    return _python("scripts/wall_sweeps.py").rstrip("\n")


def _map_line() -> str:
    """The Map's status line on the default scene (12 × 12 cells × 4 headings), from the sweep it runs."""
    s = json.loads(_python("-m", "ispace_viz", "sweep", "scenes/two_ellipses_passage.toml", "--grid", "12",
                           "--headings", "4", "--json", "--quiet"))
    e = s["end_shares"]
    line = (f"{s['starts']} starts: {100 * s['reached_share']:.0f}% reached, {100 * s['entered_share']:.0f}% entered, "
            f"{100 * e['left_room']:.0f}% left the room")
    if e["timeout"] > 0:
        line += f", {100 * e['timeout']:.0f}% timed out"
    if s["detour_median"] is not None:
        line += f"; detour median {s['detour_median']:.2f}, worst {s['detour_max']:.2f}"
    return f'"{line}"'


def _compare_lines() -> str:
    """Compare's A/B lines for Fig 8b against Fig 8a on the default scene (δ = 0.3 m against δ = 0)."""
    out = []
    for tag, delta in (("A", "0.3"), ("B", "0")):
        s = json.loads(_python("-m", "ispace_viz", "run", "scenes/two_ellipses_passage.toml", "--set",
                               f"field.boundary_layer={delta}", "--json"))
        state = {"goal": "reached the goal", "timeout": "timeout", "left_room": "left the room"}[s["end_reason"]]
        out.append(f"`{tag}: δ = {delta} m — {state} at {s['duration']:.2f} s · {s['switch_count']} switches`")
    return ", ".join(out)


#: The scenes of the GUI's Learn timing (the first is the default scene).
GUI_LEARN_SCENES = ("two_ellipses_passage", "paper_fig9", "cluttered_room")

#: The README's Python API example, run as it is printed (from a scratch folder that sees ``scenes/``).
API_EXAMPLE = """\
import ispace_viz as iv

scene = iv.load_scene("scenes/two_ellipses_passage.toml")
run = iv.run(scene)                                    # = ispace-viz run SCENE --json
print(run)
print(f"path {run['path_length']:.2f} m, {run['steps']} steps")   # any key of run --json
hard = iv.run(scene.with_({"field.boundary_layer": 0.0}))  # = --set field.boundary_layer=0
print(hard)
ax = run.plot()                                        # matplotlib Axes: zones, field lines, path
ax.figure.savefig("run.png")

swept = iv.sweep(scene, grid=12, headings=4)           # = ispace-viz sweep SCENE --grid 12 --headings 4
print(swept)
print(f"median time to goal {swept['time_to_goal_median']:.2f} s, worst detour {swept['detour_max']:.3f}")

fit = iv.learn("scenes/paper_fig9.toml", starts=4)     # = ispace-viz learn SCENE --starts 4
print(fit)
vfb = fit["vfb"]                                       # per model, as in learn --json
print(f"VFB: held-out angle error {vfb['test_angle_error_deg']:.2f}°, goal reached {vfb['reached_goal']}")
"""


def _api_example() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        os.symlink(ROOT / "scenes", Path(tmp) / "scenes")
        out = _timed("-c", API_EXAMPLE, cwd=Path(tmp)).out
    return "```python\n" + API_EXAMPLE + "```\n\nprints\n\n```\n" + out.rstrip("\n") + "\n```"


def _gui_learn() -> str:
    """Learn in the GUI with the panel's defaults on three scenes (scripts/time_replay.py: a real sandbox)."""
    run = _timed("scripts/time_replay.py", *(f"scenes/{n}.toml" for n in GUI_LEARN_SCENES))
    rows = [json.loads(ln) for ln in run.out.splitlines() if ln.startswith("{")]  # viser prints a banner too
    bad = [r for r in rows if "error" in r]
    if bad:
        raise SystemExit(f"docs_numbers: scripts/time_replay.py: {bad[0]['scene']}: {bad[0]['error']}")
    took = ", ".join(f"{r['learn_wall_s']:.1f} s on {'the default scene' if i == 0 else '`' + r['scene'] + '`'}"
                     for i, r in enumerate(rows))
    pace = min(r["live_sim_s_during_learn"] / r["learn_wall_s"] for r in rows)
    c = rows[0]
    return (f"Learn with the defaults ({c['starts']} starts, Z = {c['Z']}, J = {c['J']}) took {took}, "
            f"the live loop advancing at least {pace:.2f} s of simulated time per wall second meanwhile "
            f"(timings measured {run.measured_on()})")


def _figures_time() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        run = _timed("-m", "ispace_viz", "figures", "--out", tmp, "--quiet")
    return f"{run.seconds:.0f} s wall clock, measured {run.measured_on()}"


def _encounter() -> str:
    """The Fig 4 encounter table (``encounter scenes/fig4_two_walkers.toml --trials 40``, seed 0)."""
    run = _timed("-m", "ispace_viz", "encounter", "scenes/fig4_two_walkers.toml", "--trials", "40", "--json",
                 "--quiet")
    d = json.loads(run.out)
    names = {"none": "none", "default": "default (traffic rule)", "habit": "habit (learned)"}
    rows = ["| predict | collisions | robot reached | walkers reached | min body distance m (median / min) "
            "| time to goal s (median) |", "|---|---|---|---|---|---|"]
    for key, label in names.items():
        m = d[key]
        rows.append(f"| {label} | {m['collisions']} / {d['trials']} | {100 * m['robot_reached_share']:.0f}% "
                    f"| {100 * m['walkers_reached_share']:.0f}% | {m['min_distance_median']:.2f} / "
                    f"{m['min_distance_min']:.2f} | {m['time_to_goal_median']:.1f} |")
    guessed = d["habit_accuracy"]
    rows.append("")
    rows.append(f"Learned habit = true habit in {round(guessed * d['trials'])} / {d['trials']} trials; "
                f"{run.seconds:.0f} s wall clock, measured {run.measured_on()}.")
    return "\n".join(rows)


def _pytest(*args: str) -> tuple[str, Timed, dict[str, int]]:
    """A pytest run of this checkout: "N of the M tests", its timing and its counts by outcome."""
    run = _timed("-m", "pytest", "-q", "-p", "no:cacheprovider", *args)
    last = [ln for ln in run.out.splitlines() if re.search(r"\d+ (passed|failed)", ln)][-1]
    counts = {k: int(n) for n, k in re.findall(r"(\d+) (passed|failed|skipped|deselected|xfailed|xpassed|errors?)",
                                                 last)}
    ran = sum(v for k, v in counts.items() if k != "deselected")
    total = ran + counts.get("deselected", 0)
    return f"{ran} of the {total} tests", run, counts


def _outcomes(counts: dict[str, int]) -> str:
    """"1033 passed, 6 skipped, 1 xfailed" (deselected left out)."""
    return ", ".join(f"{n} {k}" for k, n in counts.items() if k != "deselected")


def _fast_tier() -> str:
    counts, run, _ = _pytest("-m", "not slow")
    return f"{counts} in {run.seconds:.0f} s (measured {run.measured_on()})"


def _full_suite() -> str:
    counts, run, by = _pytest()
    total = counts.split(" of the ")[1]
    return (f"{total} in {run.seconds:.0f} s ({run.seconds / 60:.0f} min; {_outcomes(by)}; "
            f"measured {run.measured_on()})")


@dataclass(frozen=True)
class Block:
    name: str
    make: Callable[[], str]
    what: str
    on_request: bool = False  # runs only when named with --only (too long for every regeneration)


BLOCKS = (
    Block("run", _cli_block("run", "scenes/two_ellipses_passage.toml"), "the `run` example"),
    Block("python-api", _api_example, "the Python API example and what it prints"),
    Block("map-line", _map_line, "the Map's status line on the default scene"),
    Block("learn-fig9", _learn_table, "the `learn scenes/paper_fig9.toml` table"),
    Block("learn-time", _learn_time, "how long that `learn` run took, on what machine, under what load"),
    Block("figures-time", _figures_time, "how long `ispace-viz figures` took, on what machine, under what load"),
    Block("wall-sweeps", _wall_sweeps, "the walls against the open plane, every shipped scene"),
    Block("compare-lines", _compare_lines, "Compare's A/B lines, Fig 8b against Fig 8a"),
    Block("encounter", _encounter, "the Fig 4 encounter table, 40 trials per predict mode"),
    Block("gui-learn", _gui_learn, "Learn in the GUI: how long on three scenes, machine and load"),
    Block("fast-tier", _fast_tier, "the fast test tier: how many tests, how long, machine and load"),
    Block("full-suite", _full_suite, "the whole test suite (~20–35 min): how many tests, how long", on_request=True),
)


def _pattern(name: str) -> re.Pattern[str]:
    n = re.escape(name)
    return re.compile(rf"(<!-- docs-numbers: {n} -->\n?)(.*?)(\n?<!-- /docs-numbers: {n} -->)", re.S)


def blocks_in(text: str) -> dict[str, str]:
    """{name: current text} of every generated block in a README text."""
    found = re.findall(r"<!-- docs-numbers: ([\w-]+) -->", text)
    return {n: _pattern(n).search(text).group(2) for n in found}


def comparable(text: str) -> list[str]:
    """The block's lines without the timing lines (what --check compares)."""
    return [ln.rstrip() for ln in text.strip().splitlines() if not TIMING.search(ln)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", default=[], choices=[b.name for b in BLOCKS])
    ap.add_argument("--check", action="store_true", help="compare with fresh runs, rewrite nothing")
    ap.add_argument("--list", action="store_true", help="list the blocks and exit")
    a = ap.parse_args(argv)
    if a.list:
        for b in BLOCKS:
            print(f"{b.name:13s} {b.what}{' (only with --only)' if b.on_request else ''}")
        return 0
    text = README.read_text(encoding="utf-8")
    present = blocks_in(text)
    bad = 0
    for b in BLOCKS:
        if (a.only and b.name not in a.only) or (b.on_request and b.name not in a.only):
            continue
        if b.name not in present:
            raise SystemExit(f"docs_numbers: README.md has no block '{b.name}' (<!-- docs-numbers: {b.name} -->)")
        fresh = b.make()
        if a.check:
            same = comparable(fresh) == comparable(present[b.name])
            bad += not same
            print(f"{b.name}: {'same' if same else 'DIFFERS'}", flush=True)
            if not same:
                print("  README:\n    " + "\n    ".join(comparable(present[b.name])))
                print("  fresh:\n    " + "\n    ".join(comparable(fresh)))
            continue
        text = _pattern(b.name).sub(lambda m, f=fresh: m.group(1) + f + m.group(3), text)
        README.write_text(text, encoding="utf-8")  # block by block: a later failure keeps the earlier runs
        print(f"{b.name}: written", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
