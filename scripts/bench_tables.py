"""Write the benchmark tables of README.md and BENCHMARKS.md from a full run's JSON.

    python -m benchmarks --json > r.json          # a full run (~5–7 min)
    cp r.json docs/data/benchmarks_latest.json
    python scripts/bench_tables.py                 # README's three tables, BENCHMARKS.md's two

The tables are the JSON's numbers and nothing else: README's "Latest run" table (ours, the baseline,
ratio, goal, met), its classroom table (one line per session count) and its crowd table, and in
BENCHMARKS.md the "Latest full run" table with its foot (``python -m benchmarks --render``'s) and the
crowd table.
The prose around them (the date, the load, what the rows say) is written by hand from the same JSON.
``--check`` only reports whether the files already hold these tables (exit 1 if not).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.crowd import markdown_table  # noqa: E402
from benchmarks.harness import fmt_value, markdown_from_json  # noqa: E402

MET = {True: "yes", False: "**NO**", None: "–"}


def _stat(value, rng, unit) -> str:
    if value is None:
        return "-"
    if not rng or rng[0] == rng[1]:
        return fmt_value(value, unit)
    return f"{fmt_value(value, unit)} ({fmt_value(rng[0], unit)}–{fmt_value(rng[1], unit)})"


def readme_table(d: dict) -> str:
    lines = ["| row | ours | against | ratio | goal | met |", "|---|---|---|---|---|---|"]
    for r in d["rows"]:
        ratio = f"{r['ratio']:.1f}×" if r["ratio"] is not None else "-"
        lines.append(f"| {r['name']} | {_stat(r['ours_value'], r['ours_range'], r['unit'])} | {r['baseline']}: "
                     f"{_stat(r['baseline_value'], r['baseline_range'], r['unit'])} | {ratio} | {r['goal']} | "
                     f"{MET[r['met']]} |")
    return "\n".join(lines)


def classroom_table(d: dict) -> str:
    lines = ["| sessions | slowest loop (sim time / wall time) | pose pushes / s per client (slowest) | server CPU "
             "(per session) | all paused | server RSS | slider → new arrows (median, max) |",
             "|---|---|---|---|---|---|---|"]
    for r in d["rows"]:
        if r["name"].startswith("classroom load") and r.get("extra"):
            for s in r["extra"]["sessions"]:
                lines.append(f"| {s['n']} | {s['ratio_min']:.2f} | {s['pushes_per_s_median']:.1f} "
                             f"({s['pushes_per_s_min']:.1f}) | {s['server_cpu_cores']:.2f} cores "
                             f"({100 * s['cores_per_session']:.1f}%) | {s['idle_cores']:.2f} cores | "
                             f"{s['rss_mb']:.0f} MB (peak {s['peak_mb']:.0f}) | {s['slider_ms_median']:.0f} ms, "
                             f"{s['slider_ms_max']:.0f} ms |")
    return "\n".join(lines)


def _replace_table_after(text: str, marker: str, table: str, what: str) -> str:
    """``text`` with the Markdown table that follows the first match of ``marker`` replaced."""
    m = re.search(marker, text)
    if m is None:
        raise SystemExit(f"{what}: no line matching {marker!r}")
    i = text.index("\n|", m.end()) + 1
    n = 0
    for line in text[i:].split("\n"):
        if not line.startswith("|"):
            break
        n += len(line) + 1
    return text[:i] + table.rstrip("\n") + "\n" + text[i + n:]


def render(d: dict, readme: str, benchmarks: str) -> tuple[str, str]:
    """(README.md, BENCHMARKS.md) with their tables written from the run ``d``."""
    crowd = markdown_table(d["crowd"])
    k = readme.index("\n## Benchmarks\n")
    head, tail = readme[:k], readme[k:]
    tail = _replace_table_after(tail, r"Latest run", readme_table(d), "README.md § Benchmarks")
    readme = head + tail
    readme = _replace_table_after(readme, r"in the full benchmark run \(BENCHMARKS.md\):", classroom_table(d),
                                  "README.md classroom")
    readme = _replace_table_after(readme, r"so their ratios hold on a slower host\):", crowd, "README.md crowd")
    k = benchmarks.index("## Latest full run")
    e = benchmarks.index("\n| row |", k) + 1
    end = benchmarks.index("\n", benchmarks.index("\n- versions:", e) + 1)  # the render ends with that line
    benchmarks = benchmarks[:e] + markdown_from_json(d).rstrip("\n") + benchmarks[end:]
    benchmarks = _replace_table_after(benchmarks, r"runs these rows alone\):", crowd, "BENCHMARKS.md crowd")
    return readme, benchmarks


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("json", nargs="?", default=str(ROOT / "docs/data/benchmarks_latest.json"))
    ap.add_argument("--check", action="store_true", help="report whether the tables are current; write nothing")
    args = ap.parse_args(argv)
    d = json.loads(Path(args.json).read_text())
    paths = (ROOT / "README.md", ROOT / "BENCHMARKS.md")
    old = tuple(p.read_text() for p in paths)
    new = render(d, *old)
    if args.check:
        stale = [p.name for p, a, b in zip(paths, old, new, strict=True) if a != b]
        print("tables current" if not stale else f"tables differ from {args.json}: {', '.join(stale)}")
        return 1 if stale else 0
    for p, a, b in zip(paths, old, new, strict=True):
        if a != b:
            p.write_text(b)
    print(f"tables written from {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
