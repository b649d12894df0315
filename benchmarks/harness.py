"""Timing, rows and reporting shared by every benchmark row.

A row measures ours and (where there is one) a baseline in the same process run, each as the
median over repeats with the min–max range, and states its goal and whether it was met. A row
that cannot run (a peer is not installed, a module has not landed) is still reported, with
``available: false`` and the reason, so the other rows are unaffected.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from importlib import metadata


@dataclass
class Stat:
    """Median and range of repeated measurements (seconds, or the row's unit)."""

    median: float
    lo: float
    hi: float
    n: int
    other: Stat | None = None  # the same timings on the other clock (wall vs CPU), if measured
    clock: str | None = None  # "cpu" or "wall"

    @staticmethod
    def of(values: list[float]) -> Stat:
        return Stat(statistics.median(values), min(values), max(values), len(values))


#: What a timing measures: "cpu" (CPU time of this process, the default) or "wall".
#: This machine's 2 cores are shared with other sessions: wall time then also counts the time the
#: scheduler gave to someone else (measured: wall medians up to 2× the CPU time under load).
#: CPU time measures the work done, for ours and the peers alike; wall time is kept alongside.
CLOCK = os.environ.get("ISPACE_BENCH_CLOCK", "cpu")


def measure(fn: Callable[[], object], repeats: int, number: int = 1, warmup: int = 1,
            clock: str | None = None) -> Stat:
    """Seconds per call of fn: `repeats` timings of `number` calls each, after `warmup` calls.

    Returns the statistic of ``clock`` (default :data:`CLOCK`); ``.other`` holds the other clock's.
    Multithreaded code (BLAS) should pass clock="wall": its idle threads spin, and CPU time counts
    the spinning of every thread.
    """
    for _ in range(warmup):
        fn()
    cpu, wall = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        for _ in range(number):
            fn()
        wall.append((time.perf_counter() - t0) / number)
        cpu.append((time.process_time() - c0) / number)
    main, other = (cpu, wall) if (clock or CLOCK) == "cpu" else (wall, cpu)
    st = Stat.of(main)
    st.clock = clock or CLOCK
    st.other = Stat.of(other)
    return st


def measure_interleaved(fns: dict[str, Callable[[], object]], repeats: int, number: int | dict[str, int] = 1,
                        warmup: int = 1, clock: str | None = None) -> dict[str, Stat]:
    """Seconds per call of each fn, their repeats interleaved: A B, B A, A B, … (every fn once per
    round, the order reversed every other round), so a change of machine load during the row hits
    ours and its baseline alike and a steady drift does not favour the one timed first.

    Args:
        fns: name → the call to time (ours, the baseline, variants).
        repeats: rounds; each fn gets one timing of ``number`` calls per round.
        number: calls per timing (one for all, or per name).
        warmup: untimed calls of each fn first.
        clock: as in :func:`measure`.

    Returns:
        name → :class:`Stat` on ``clock`` (``.other``: the other clock).
    """
    names = list(fns)
    per = {k: (number[k] if isinstance(number, dict) else number) for k in names}
    for k in names:
        for _ in range(warmup):
            fns[k]()
    cpu: dict[str, list[float]] = {k: [] for k in names}
    wall: dict[str, list[float]] = {k: [] for k in names}
    for r in range(repeats):
        for k in (names if r % 2 == 0 else names[::-1]):
            fn, m = fns[k], per[k]
            c0, t0 = time.process_time(), time.perf_counter()
            for _ in range(m):
                fn()
            wall[k].append((time.perf_counter() - t0) / m)
            cpu[k].append((time.process_time() - c0) / m)
    out = {}
    use = clock or CLOCK
    for k in names:
        main, other = (cpu[k], wall[k]) if use == "cpu" else (wall[k], cpu[k])
        st = Stat.of(main)
        st.clock, st.other = use, Stat.of(other)
        out[k] = st
    return out


@dataclass
class Row:
    """One line of the table (the ``--json`` row object is :meth:`as_json`).

    ``ratio`` is baseline / ours (how many times less time or memory ours takes); for rows
    whose baseline is a limit (``baseline`` starts with "limit"), it is the limit over ours; for
    a rate (``higher_is_better``, e.g. steps/s) it is ours / baseline.
    """

    name: str
    ours: str
    baseline: str
    goal: str
    unit: str = "s"
    ours_stat: Stat | None = None
    baseline_stat: Stat | None = None
    met: bool | None = None
    detail: str = ""
    available: bool = True
    reason: str | None = None
    extra: dict = field(default_factory=dict)
    higher_is_better: bool = False  # a rate (steps/s): ratio = ours / baseline

    @property
    def ratio(self) -> float | None:
        if self.ours_stat is None or self.baseline_stat is None or self.ours_stat.median <= 0:
            return None
        if self.higher_is_better:
            return self.ours_stat.median / self.baseline_stat.median
        return self.baseline_stat.median / self.ours_stat.median

    def as_json(self) -> dict:
        """The row object of ``--json``: ``ours_s``/``baseline_s`` are seconds (null for a row in
        another unit, e.g. MB); ``ours_value``/``baseline_value`` are always in ``unit``."""
        o, b = self.ours_stat, self.baseline_stat
        secs = self.unit == "s"
        return {
            "name": self.name,
            "ours": self.ours,
            "ours_s": o.median if (o and secs) else None,
            "baseline": self.baseline,
            "baseline_s": b.median if (b and secs) else None,
            "ratio": self.ratio,
            "goal": self.goal,
            "met": self.met,
            "unit": self.unit,
            "ours_value": o.median if o else None,
            "ours_range": [o.lo, o.hi] if o else None,
            "baseline_value": b.median if b else None,
            "baseline_range": [b.lo, b.hi] if b else None,
            "clock": (o.clock or CLOCK) if (o and secs) else None,
            "ours_other_clock_s": o.other.median if (o and o.other) else None,
            "baseline_other_clock_s": b.other.median if (b and b.other) else None,
            "repeats": o.n if o else 0,
            "detail": self.detail,
            "available": self.available,
            "reason": self.reason,
            **({"extra": self.extra} if self.extra else {}),
        }


def not_available(row: Row, reason: str) -> Row:
    row.available, row.reason, row.met = False, reason, None
    return row


def run_row(fn: Callable[[bool], Row], quick: bool) -> Row:
    """Run one row; an unexpected error becomes a not-available row naming it (never a crash)."""
    try:
        return fn(quick)
    except Exception as e:  # noqa: BLE001 - a broken row must not hide the others
        name = getattr(fn, "row_name", fn.__name__)
        tb = traceback.extract_tb(e.__traceback__)[-1]
        return not_available(Row(name, "-", "-", getattr(fn, "row_goal", "-")),
                             f"error: {e.__class__.__name__}: {e} ({os.path.basename(tb.filename)}:{tb.lineno})")


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem_gb = None
    try:
        with open("/proc/meminfo", encoding="utf-8") as f:
            mem_gb = int(f.readline().split()[1]) / 2**20
    except (OSError, ValueError, IndexError):
        pass
    return {
        "platform": platform.platform(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gb": round(mem_gb, 1) if mem_gb else None,
        "python": sys.version.split()[0],
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
        "clock": CLOCK,
    }


def cpu_ticks() -> tuple[int, int] | None:
    """(steal, total) clock ticks of all CPUs since boot (/proc/stat; None elsewhere): the time the
    hypervisor ran someone else on this VM's vCPUs, and everything."""
    try:
        with open("/proc/stat", encoding="utf-8") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    return (v[7], sum(v[:8])) if len(v) >= 8 else None


def steal_percent(before: tuple[int, int] | None, after: tuple[int, int] | None) -> float | None:
    """Steal time between two :func:`cpu_ticks` readings, % of all CPU time (None if unreadable)."""
    if before is None or after is None or after[1] <= before[1]:
        return None
    return 100.0 * (after[0] - before[0]) / (after[1] - before[1])


#: The host-speed probe's work: a fixed pure-Python loop (one core, no library, no memory traffic),
#: timed this many times (the best is the probe).
PROBE_ITERATIONS = 300_000
PROBE_REPEATS = 5


def host_probe_ms(repeats: int = PROBE_REPEATS) -> float:
    """CPU ms of a fixed pure-Python loop, best of ``repeats``: how fast this host runs one core right
    now. The same machine type ran the same code 1.5–2× apart by the hour (issue 23), so a run states
    it beside its load, and two runs compare only with their probes."""
    best = math.inf
    for _ in range(repeats):
        t = time.process_time()
        acc = 0.0
        for i in range(PROBE_ITERATIONS):
            acc += (i & 7) * 0.5
        best = min(best, time.process_time() - t)
    return best * 1e3


def versions() -> dict:
    out = {}
    for dist in ("ispace-viz", "numpy", "scipy", "viser", "ir-sim", "shapely", "matplotlib"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def fmt_value(v: float | None, unit: str) -> str:
    if v is None or not math.isfinite(v):
        return "-"
    if unit == "MB":
        return f"{v:.0f} MB"
    if unit.startswith("%"):
        return f"{v:.1f} {unit}"
    if unit != "s":
        return f"{v:,.0f} {unit}"
    if v >= 1:
        return f"{v:.2f} s"
    if v >= 1e-3:
        return f"{v * 1e3:.2f} ms"
    return f"{v * 1e6:.1f} µs"


def fmt_stat(s: Stat | None, unit: str) -> str:
    if s is None:
        return "-"
    if s.n <= 1:
        return fmt_value(s.median, unit)
    return f"{fmt_value(s.median, unit)} ({fmt_value(s.lo, unit)}–{fmt_value(s.hi, unit)})"


def table(rows: list[Row], markdown: bool = False) -> str:
    """The terminal (or Markdown) table of all rows."""
    head = ["row", "ours", "median (min–max)", "baseline", "median (min–max)", "ratio", "goal", "met"]
    body = []
    for r in rows:
        if not r.available:
            body.append([r.name, r.ours, "-", r.baseline, "-", "-", r.goal, f"not available: {r.reason}"])
            continue
        ratio = f"{r.ratio:.1f}×" if r.ratio is not None else "-"
        met = {True: "yes", False: "NO", None: "-"}[r.met]
        body.append([r.name, r.ours, fmt_stat(r.ours_stat, r.unit), r.baseline, fmt_stat(r.baseline_stat, r.unit),
                     ratio, r.goal, met + (f" ({r.detail})" if r.detail else "")])
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
        return "\n".join(lines)
    widths = [max(len(str(x[i])) for x in [head, *body]) for i in range(len(head) - 1)]
    out = []
    for row in [head, *body]:
        out.append("  ".join(str(c).ljust(w) for c, w in zip(row[:-1], widths, strict=True)) + "  " + row[-1])
        if row is head:
            out.append("-" * (sum(widths) + 2 * len(widths) + 10))
    return "\n".join(out)


def markdown_from_json(out: dict) -> str:
    """BENCHMARKS.md's table, machine and versions from a saved ``--json`` object."""

    def stat(value, rng, unit: str) -> str:
        if value is None:
            return "-"
        if not rng or rng[0] == rng[1]:
            return fmt_value(value, unit)
        return f"{fmt_value(value, unit)} ({fmt_value(rng[0], unit)}–{fmt_value(rng[1], unit)})"

    head = ["row", "ours", "median (min–max)", "baseline", "median (min–max)", "ratio", "goal", "met"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in out["rows"]:
        if not r["available"]:
            cells = [r["name"], r["ours"], "-", r["baseline"], "-", "-", r["goal"], f"not available: {r['reason']}"]
        else:
            met = {True: "**yes**", False: "**NO**", None: "-"}[r["met"]]
            cells = [r["name"], r["ours"], stat(r["ours_value"], r["ours_range"], r["unit"]), r["baseline"],
                     stat(r["baseline_value"], r["baseline_range"], r["unit"]),
                     f"{r['ratio']:.1f}×" if r["ratio"] is not None else "-", r["goal"],
                     met + (f" ({r['detail']})" if r["detail"] else "")]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    m, v = out["machine"], out["versions"]
    lines += ["", f"- date: {out.get('date_utc')}, mode: {out.get('mode')}, run time {out.get('seconds', 0):.0f} s",
              f"- machine: {m['cpu']}, {m['cores']} cores, {m['memory_gb']} GB, {m['platform']}, Python {m['python']}",
              f"- clock: {m.get('clock')} time (see below); load average (1 min) "
              f"{m.get('load_average_1min_at_start')} at start, {m.get('load_average_1min_at_end')} at end; "
              f"OPENBLAS_CORETYPE={m.get('OPENBLAS_CORETYPE')}",
              *([f"- host: {host_line(m)}"] if "probe_ms_at_start" in m else []),
              "- versions: " + ", ".join(f"{k} {val}" for k, val in v.items() if val)]
    return "\n".join(lines)


def host_line(m: dict) -> str:
    """The host's speed probe at both ends of a run and its steal, from the run's ``machine`` dict."""
    steal = m.get("steal_percent")
    return (f"speed probe (a fixed pure-Python loop, CPU ms, best of {PROBE_REPEATS}; smaller is faster) "
            f"{m['probe_ms_at_start']:.1f} ms at start, {m['probe_ms_at_end']:.1f} ms at end; steal "
            + (f"{steal:.1f}% of CPU time during the run" if steal is not None else "not readable"))


def report(rows: list[Row]) -> dict:
    return {"rows": [r.as_json() for r in rows], "machine": machine(), "versions": versions()}


__all__ = ["Stat", "Row", "measure", "measure_interleaved", "not_available", "run_row", "machine", "versions", "table",
           "report", "asdict"]
