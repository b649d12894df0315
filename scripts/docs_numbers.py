"""Regenerate the README's example outputs and tables from real runs (so they cannot drift).

Usage: python scripts/docs_numbers.py [--only NAME ...] [--check] [--list]

The README holds generated blocks between two markers::

    <!-- docs-numbers: NAME -->
    …generated text…
    <!-- /docs-numbers: NAME -->

Each NAME is one entry of :data:`BLOCKS`: a command run here (this checkout, ``python -m
ispace_viz`` or a script) and how its output becomes Markdown. ``--check`` rewrites nothing and
exits 1 if a block differs from a fresh run in anything but its timing lines (tests/test_docs.py
runs ``--check`` on a sample). Every block states when and where it was measured in the README
text around it; a run that changes the numbers changes the file, which is the point.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: Lines that carry a wall-clock figure (they differ on every machine and run): never compared.
TIMING = re.compile(r"steps/s|\bs CPU\b|timings|fit s|replay s")


def _python(*args: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    res = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, env=env, timeout=1800)
    if res.returncode != 0:
        raise SystemExit(f"docs_numbers: {' '.join(args)} failed:\n{res.stderr.strip()}")
    return res.stdout


def _cli_block(*args: str) -> Callable[[], str]:
    def make() -> str:
        out = _python("-m", "ispace_viz", *args).rstrip("\n")
        return "```\n$ ispace-viz " + " ".join(args) + "\n" + out + "\n```"
    return make


def _learn_table() -> str:
    out = _python("-m", "ispace_viz", "learn", "scenes/paper_fig9.toml", "--quiet")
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


@dataclass(frozen=True)
class Block:
    name: str
    make: Callable[[], str]
    what: str


BLOCKS = (
    Block("run", _cli_block("run", "scenes/two_ellipses_passage.toml"), "the `run` example"),
    Block("map-line", _map_line, "the Map's status line on the default scene"),
    Block("learn-fig9", _learn_table, "the `learn scenes/paper_fig9.toml` table"),
    Block("wall-sweeps", _wall_sweeps, "the walls against the open plane, every shipped scene"),
    Block("compare-lines", _compare_lines, "Compare's A/B lines, Fig 8b against Fig 8a"),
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
            print(f"{b.name:12s} {b.what}")
        return 0
    text = README.read_text(encoding="utf-8")
    present = blocks_in(text)
    bad = 0
    for b in BLOCKS:
        if a.only and b.name not in a.only:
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
        print(f"{b.name}: written", flush=True)
    if not a.check:
        README.write_text(text, encoding="utf-8")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
