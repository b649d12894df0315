"""The benchmarks run in quick mode and report every row (structure only: no timing assertions)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

from tests.conftest import ROOT

ROW_PREFIXES = (
    "field ρ + J", "zone fields ρ + J", "one controller + kinematics step", "200-beam range scan", "batch rollouts",
    "slider change → 50×50 arrows", "fit PBG + VFB", "server memory", "single-robot step",
    "ispace-viz start-up to the URL", "live loop headroom", "Map outcomes 12×12×4",
    "classroom load: 20 per-client sessions", "classroom load: 40 per-client sessions",
    "robot step among 1 walker", "robot step among 5 walkers", "robot step among 20 walkers",
)


def test_quick_benchmarks_report_every_row():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    r = subprocess.run([sys.executable, "-m", "benchmarks", "--quick", "--json"], capture_output=True, text=True,
                       cwd=str(ROOT), env=env, timeout=600)  # the Map and classroom rows start servers
    assert r.returncode == 0, r.stderr[-2000:]

    def reject(c):
        raise ValueError(f"non-strict JSON constant {c}")

    out = json.loads(r.stdout, parse_constant=reject)  # stdout is exactly one strict JSON object
    assert set(out) >= {"rows", "machine", "versions"}
    assert out["machine"]["cores"] >= 1 and out["versions"]["numpy"]
    m = out["machine"]  # the host's speed at both ends of the run, and the steal, are in the report
    assert 0 < m["probe_ms_at_start"] < 10_000 and 0 < m["probe_ms_at_end"] < 10_000
    assert m["steal_percent"] is None or 0 <= m["steal_percent"] <= 100
    names = [row["name"] for row in out["rows"]]
    for prefix in ROW_PREFIXES:
        assert sum(n.startswith(prefix) for n in names) == 1, (prefix, names)
    for row in out["rows"]:
        for key in ("name", "ours_s", "baseline", "baseline_s", "ratio", "goal", "met"):
            assert key in row, (row["name"], key)
        if not row["available"]:
            assert row["reason"] and row["met"] is None, row
            continue
        assert row["reason"] is None
        value = row["ours_s"] if row["unit"] == "s" else row["ours_value"]
        assert isinstance(value, float) and math.isfinite(value) and value > 0, row
        lo, hi = row["ours_range"]
        assert lo <= value <= hi
        if row["baseline_value"] is not None:
            assert math.isfinite(row["baseline_value"]) and row["ratio"] > 0
            want = value / row["baseline_value"] if row["unit"] == "steps/s" else row["baseline_value"] / value
            assert math.isclose(row["ratio"], want, rel_tol=1e-9)
        assert row["met"] in (True, False) or row["goal"].startswith("-")
    # The rows that only need this branch's own code are always measured.
    core = [row for row in out["rows"] if row["name"].startswith(("field", "zone fields", "batch", "single-robot"))]
    assert len(core) == 4 and all(row["available"] for row in core)


def test_the_host_probe_and_the_steal_reading_measure_what_they_say():
    from benchmarks.harness import PROBE_ITERATIONS, cpu_ticks, host_probe_ms, markdown_from_json, steal_percent

    a = cpu_ticks()
    one = host_probe_ms(repeats=1)
    b = cpu_ticks()
    assert one > 0 and PROBE_ITERATIONS > 0
    if a is not None:  # Linux: ticks only grow, and the share is a percentage
        assert b[1] >= a[1] and b[0] >= a[0]
        share = steal_percent(a, (a[0] + 1, a[1] + 4))
        assert share == 25.0 and steal_percent(a, a) is None
    out = {"rows": [], "versions": {}, "machine": {"cpu": "x", "cores": 2, "memory_gb": 1, "platform": "p",
                                                   "python": "3", "probe_ms_at_start": 12.0, "probe_ms_at_end": 18.5,
                                                   "steal_percent": 0.4}}
    foot = markdown_from_json(out)
    assert "12.0 ms at start, 18.5 ms at end" in foot and "steal 0.4%" in foot
