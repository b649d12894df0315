"""Regenerate the headless outputs and diff them against a saved baseline folder.

usage: python scripts/compare_outputs.py BASELINE_DIR [--tol 1e-9] [--only run|sweep|learn|encounter|figures ...]
       [--keep DIR] [--record]

``--record`` writes the outputs into BASELINE_DIR (creating it) instead of comparing: run it before
a refactor, then run without it after.

Runs this checkout's CLI (``python -m ispace_viz`` with the current PYTHONPATH) for every shipped
scene and compares, to an absolute tolerance, what the baseline folder holds:

- ``run_<scene>.json``  = ``run SCENE --json`` (minus wall_seconds, steps_per_second)
- ``traj_<scene>.npz``  = ``run SCENE --out`` (every array; end_reason exactly)
- ``sweep_<scene>.json/.npz`` = ``sweep SCENE --grid 12 --headings 4 --json --out``
  (minus seconds, robot_steps_per_second, out)
- ``learn_fig9.json`` = ``learn scenes/paper_fig9.toml --json``;
  ``learn_all_passage.json`` = ``learn scenes/two_ellipses_passage.toml --teacher all --json``
  (minus every timing field: timings, *_seconds, fit_seconds)
- ``encounter_fig4.json`` = ``encounter scenes/fig4_two_walkers.toml --trials 8 --json``
- ``figures.json`` = ``figures --json`` (the claims, numbers and verdicts of every figure; --only figures)

Prints one line per compared file and a last line ``N files equal, M differ``; exit 1 when any
differs. Numbers compare to ``--tol`` absolute, everything else exactly.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "scenes").glob("*.toml"))
#: Wall-clock fields: never compared.
TIMING_KEYS = {"wall_seconds", "steps_per_second", "seconds", "robot_steps_per_second", "out", "timings",
               "replay_seconds", "fit_seconds",
               "png", "svg", "json"}  # (the figures' file paths: a temporary folder each run)


def cli(*args: str) -> str:
    out = subprocess.run([sys.executable, "-m", "ispace_viz", *args], cwd=ROOT, capture_output=True, text=True,
                         env={**os.environ})
    if out.returncode != 0:
        raise RuntimeError(f"ispace_viz {' '.join(args)} failed ({out.returncode}): {out.stderr.strip()[-400:]}")
    return out.stdout


def diff_json(a: object, b: object, tol: float, where: str = "") -> list[str]:
    """Differences between two JSON values (numbers to tol), as 'path: a != b' lines."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k in TIMING_KEYS:
                continue
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'new' if k in a else 'baseline'}")
                continue
            out += diff_json(a[k], b[k], tol, f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in diff_json(x, y, tol, f"{where}[{i}]")]
    num = (int, float)
    if isinstance(a, num) and isinstance(b, num) and not isinstance(a, bool) and not isinstance(b, bool):
        if math.isfinite(a) and math.isfinite(b) and abs(a - b) <= tol:
            return []
        return [] if a == b else [f"{where}: {a!r} != {b!r} (diff {abs(a - b):.3g})"]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def diff_npz(new: Path, old: Path, tol: float, skip: tuple[str, ...] = ()) -> list[str]:
    out = []
    with np.load(new, allow_pickle=False) as zn, np.load(old, allow_pickle=False) as zo:
        keys = set(zn.files) | set(zo.files)
        for k in sorted(keys - set(skip)):
            if k not in zn.files or k not in zo.files:
                out.append(f"{k}: only in {'new' if k in zn.files else 'baseline'}")
                continue
            x, y = zn[k], zo[k]
            if x.shape != y.shape:
                out.append(f"{k}: shape {x.shape} != {y.shape}")
            elif x.dtype.kind in "fc":
                same_nan = np.isnan(x) & np.isnan(y)
                same_inf = np.isinf(x) & np.isinf(y) & (np.sign(x) == np.sign(y))
                with np.errstate(invalid="ignore"):
                    err = np.where(same_nan | same_inf, 0.0, np.abs(x - y))
                bad = ~(err <= tol)
                if bad.any():
                    out.append(f"{k}: {int(bad.sum())} values differ, worst {np.nanmax(np.where(bad, err, 0)):.3g}")
            elif not np.array_equal(x, y):
                out.append(f"{k}: not equal")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("baseline", type=Path)
    p.add_argument("--tol", type=float, default=1e-9)
    p.add_argument("--only", action="append", choices=("run", "sweep", "learn", "encounter", "figures"), default=[])
    p.add_argument("--keep", type=Path, help="write the new outputs here (default: a temporary folder)")
    p.add_argument("--record", action="store_true", help="write the outputs into BASELINE_DIR, compare nothing")
    args = p.parse_args(argv)
    kinds = args.only or ["run", "sweep", "learn", "encounter"]
    tmp = tempfile.TemporaryDirectory()
    work = args.baseline if args.record else (args.keep or Path(tmp.name))
    work.mkdir(parents=True, exist_ok=True)
    results: list[tuple[str, list[str]]] = []

    def check_json(name: str, text: str) -> None:
        (work / name).write_text(text)
        if args.record:
            print(f"{name}: recorded", flush=True)
            return
        if not (args.baseline / name).is_file():
            print(f"{name}: new (no baseline)", flush=True)
            return
        results.append((name, diff_json(json.loads(text), json.loads((args.baseline / name).read_text()), args.tol)))
        print(f"{name}: {'equal' if not results[-1][1] else 'DIFFERS'}", flush=True)

    def check_npz(name: str, skip: tuple[str, ...] = ()) -> None:
        if args.record:
            print(f"{name}: recorded", flush=True)
            return
        if not (args.baseline / name).is_file():
            print(f"{name}: new (no baseline)", flush=True)
            return
        results.append((name, diff_npz(work / name, args.baseline / name, args.tol, skip)))
        print(f"{name}: {'equal' if not results[-1][1] else 'DIFFERS'}", flush=True)

    for scene in SCENES:
        s = scene.stem
        if "run" in kinds:
            check_json(f"run_{s}.json", cli("run", str(scene), "--json", "--out", str(work / f"traj_{s}.npz")))
            check_npz(f"traj_{s}.npz")
        if "sweep" in kinds:
            check_json(f"sweep_{s}.json", cli("sweep", str(scene), "--grid", "12", "--headings", "4", "--json",
                                              "--quiet", "--out", str(work / f"sweep_{s}.npz")))
            check_npz(f"sweep_{s}.npz")
    if "learn" in kinds:
        check_json("learn_fig9.json", cli("learn", "scenes/paper_fig9.toml", "--json", "--quiet"))
        check_json("learn_all_passage.json",
                   cli("learn", "scenes/two_ellipses_passage.toml", "--teacher", "all", "--json", "--quiet"))
    if "encounter" in kinds:
        check_json("encounter_fig4.json",
                   cli("encounter", "scenes/fig4_two_walkers.toml", "--trials", "8", "--json", "--quiet"))
    if "figures" in kinds:
        with tempfile.TemporaryDirectory() as figs:
            check_json("figures.json", cli("figures", "--out", figs, "--json", "--quiet"))
    if args.record:
        print(f"recorded in {work}")
        return 0
    bad = [(n, d) for n, d in results if d]
    for name, d in bad:
        print(f"--- {name}")
        for line in d[:20]:
            print(f"    {line}")
        if len(d) > 20:
            print(f"    ... {len(d) - 20} more")
    print(f"{len(results) - len(bad)} files equal, {len(bad)} differ (tolerance {args.tol:g})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
