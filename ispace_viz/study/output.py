"""A study's rows on disk (CSV, or Parquet with pyarrow) and as a figure (matplotlib, Agg).

Both are checked before the study runs (:func:`check_out`, :func:`check_plot`) so that a bad
path or a missing library costs nothing; matplotlib and pyarrow are imported only when used.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ispace_viz.scene import SceneError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: The row's outcome columns, in the order of the table, the CSV and the figure.
ROW_KEYS = ("scenes", "starts", "reached_share", "entered_share", "left_room_share", "timeout_share",
            "time_to_goal_median", "detour_median", "detour_max", "min_clearance")
SHARES = ("reached_share", "entered_share", "left_room_share", "timeout_share")


def check_out(path: str) -> None:
    """Raise a one-line error now if ``--out`` cannot be written later."""
    suffix = Path(path).suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise SceneError("--out", path, "must end in .csv or .parquet")
    if suffix == ".parquet" and importlib.util.find_spec("pyarrow") is None:
        raise SceneError("--out", path, "writing Parquet needs pyarrow (pip install pyarrow); or write .csv")
    if not Path(path).resolve().parent.is_dir():
        raise SceneError("--out", path, "its folder does not exist")


def check_plot(path: str) -> None:
    """Raise a one-line error now if ``--plot`` names a format matplotlib cannot write."""
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in formats:
        raise SceneError("--plot", path, f"unknown figure format (use one of: {', '.join(sorted(formats))})")
    if not Path(path).resolve().parent.is_dir():
        raise SceneError("--plot", path, "its folder does not exist")


def _cell(v: Any) -> Any:
    """A parameter value as one CSV / Parquet cell: lists and tables as JSON text."""
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return v


def flat_rows(rows: list[dict[str, Any]]) -> tuple[list[str], list[dict[str, Any]]]:
    """(columns, records): one column per varied key (as spelled in the study), then :data:`ROW_KEYS`."""
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r["params"] if k not in keys)
    records = [{**{k: _cell(r["params"].get(k)) for k in keys}, **{k: r[k] for k in ROW_KEYS}} for r in rows]
    return keys + list(ROW_KEYS), records


def write_rows(path: str, rows: list[dict[str, Any]]) -> None:
    """Write the rows as CSV (empty cell = no value) or, for ``.parquet``, as a Parquet table."""
    columns, records = flat_rows(rows)
    if Path(path).suffix.lower() == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        pq.write_table(pa.Table.from_pylist(records), path)
        return
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for rec in records:
            w.writerow({k: ("" if v is None else v) for k, v in rec.items()})


def _label(v: Any) -> str:
    return v if isinstance(v, str) else json.dumps(v)


def plot_rows(path: str, title: str, rows: list[dict[str, Any]]) -> Figure:
    """Each outcome share against the varied parameters: one panel per share.

    The x axis is the first varied key with more than one value (numeric when all its values are
    numbers, else one tick per value); each combination of the other varied keys is one line.
    """
    from matplotlib.figure import Figure

    keys = list(rows[0]["params"]) if rows else []
    varied = [k for k in keys if len({_label(r["params"][k]) for r in rows}) > 1]
    xkey = varied[0] if varied else None
    others = [k for k in varied if k != xkey]  # keys with one value name no line
    xs_raw = [r["params"][xkey] for r in rows] if xkey else [0] * len(rows)
    numeric = xkey is not None and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs_raw)
    ticks: list[str] = []
    for v in xs_raw:
        if _label(v) not in ticks:
            ticks.append(_label(v))
    xpos = [float(v) if numeric else float(ticks.index(_label(v))) for v in xs_raw]
    series: dict[str, list[int]] = {}
    for i, r in enumerate(rows):
        name = ", ".join(f"{k} = {_label(r['params'][k])}" for k in others) or "all"
        series.setdefault(name, []).append(i)

    fig = Figure(figsize=(10, 7), layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    for ax, share in zip(axs.ravel(), SHARES, strict=True):
        for name, idx in series.items():
            ys = [rows[i][share] for i in idx]
            ax.plot([xpos[i] for i in idx], [math.nan if y is None else y for y in ys], "o-", label=name)
        ax.set_title(share.replace("_", " "))
        ax.set_ylim(-0.03, 1.03)
        ax.grid(True, alpha=0.3)
        if not numeric:
            ax.set_xticks(range(len(ticks)), ticks if xkey else ["all"])
    for ax in axs[1]:
        ax.set_xlabel(xkey or "")
    if len(series) > 1:
        axs[0, 0].legend(fontsize="small")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    return fig
