"""Metrics of a learned model: fit angle errors, and a replay against its teacher (docs/learn.md, step 6)."""

from __future__ import annotations

import numpy as np

from ispace_viz.core.run.metrics import run_metrics
from ispace_viz.core.run.record import Trajectory
from ispace_viz.learn.models import GuidingModel
from ispace_viz.learn.tracing import TraceSamples

Array = np.ndarray

#: Replay points handled per block in :func:`path_deviation` (bounds the pairwise memory).
BLOCK = 512


def angle_errors_deg(model: GuidingModel, samples: TraceSamples) -> Array:
    """|angle between the model's y and the target direction| at each sample, degrees."""
    if len(samples) == 0:
        return np.zeros(0)
    y = model.output(samples.scans)
    d = samples.targets
    cross = y[:, 0] * d[:, 1] - y[:, 1] * d[:, 0]
    dot = y[:, 0] * d[:, 0] + y[:, 1] * d[:, 1]
    return np.degrees(np.abs(np.arctan2(cross, dot)))


def error_stats(err_deg: Array) -> tuple[float | None, float | None]:
    """(median, 90th percentile) of angle errors, None for no samples."""
    if err_deg.size == 0:
        return None, None
    return float(np.median(err_deg)), float(np.percentile(err_deg, 90))


def _decimate(path: Array, spacing_m: float) -> Array:
    """Keep polyline vertices at least spacing_m apart along the path (and the last one)."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    keep = np.unique(np.searchsorted(s, np.arange(0.0, s[-1], spacing_m)))
    keep = np.union1d(keep, [len(path) - 1])
    return path[keep]


def point_to_path(points: Array, path: Array, spacing_m: float = 0.01) -> Array:
    """Distance (M,) of each point to the polyline ``path`` (T, 2), m.

    The path is decimated to vertices ≥ spacing_m apart (its chord error is far below that).
    Exact point-to-segment distances, in blocks of points; each block only looks at the segments
    that can be nearest: those whose bounding box comes within U of the block's, U being the block's
    largest distance to its nearest path *vertex* (an upper bound of every answer in the block).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    poly = _decimate(np.asarray(path, dtype=float).reshape(-1, 2), spacing_m)
    if len(poly) == 1:
        return np.hypot(pts[:, 0] - poly[0, 0], pts[:, 1] - poly[0, 1])
    from scipy.spatial import cKDTree

    a, e = poly[:-1], np.diff(poly, axis=0)
    ee = np.maximum(np.einsum("sc,sc->s", e, e), 1e-18)
    seg_lo, seg_hi = np.minimum(poly[:-1], poly[1:]), np.maximum(poly[:-1], poly[1:])
    vertex_d, _ = cKDTree(poly).query(pts)
    out = np.empty(len(pts))
    for i in range(0, len(pts), BLOCK):
        blk = pts[i:i + BLOCK]
        u = vertex_d[i:i + BLOCK].max() + 1e-12
        lo, hi = blk.min(axis=0) - u, blk.max(axis=0) + u
        near = np.nonzero(np.all((seg_hi >= lo) & (seg_lo <= hi), axis=1))[0]
        p = blk[:, None, :]
        t = np.clip(np.einsum("msc,sc->ms", p - a[near], e[near]) / ee[near], 0.0, 1.0)
        q = a[near] + t[..., None] * e[near]
        out[i:i + BLOCK] = np.sqrt(np.min(np.sum((p - q) ** 2, axis=-1), axis=1))
    return out


def path_deviation(replay: Trajectory, teacher: Trajectory) -> tuple[float, float]:
    """(mean, max) distance of the replay's points to the teacher's path, m."""
    d = point_to_path(np.column_stack([replay.x, replay.y]), np.column_stack([teacher.x, teacher.y]))
    return float(d.mean()), float(d.max())


#: The keys of :func:`ispace_viz.core.run.metrics.run_metrics` a replay's summary reports.
REPLAY_RUN_KEYS = ("reached_goal", "time_to_goal", "end_reason", "entered_zone", "min_clearance", "heading_tv",
                   "path_length", "beta_flips")


def replay_metrics(replay: Trajectory, teacher: Trajectory) -> dict:
    """The replay-vs-teacher part of a model's summary (strict-JSON-safe): the deviation from the
    teacher's path and the replay's own :func:`~ispace_viz.core.run.metrics.run_metrics`."""
    mean_dev, max_dev = path_deviation(replay, teacher)
    run = run_metrics(replay)
    return {"mean_deviation": mean_dev, "max_deviation": max_dev, **{k: run[k] for k in REPLAY_RUN_KEYS}}


def heldout_metrics(replays: list[Trajectory], teachers: list[Trajectory]) -> dict:
    """Closed-loop generalisation: replays from the held-out starts against their teacher runs."""
    n = len(replays)
    devs = [path_deviation(r, t)[0] for r, t in zip(replays, teachers, strict=True)]
    return {
        "heldout_starts": n,
        "heldout_mean_deviation": float(np.mean(devs)) if n else None,
        "heldout_reached_goal": sum(r.end_reason == "goal" for r in replays),
        "heldout_entered_zone": sum(bool(np.any(r.clearance < 0)) for r in replays),
    }


def fit_metrics(model: GuidingModel, train: TraceSamples, test: TraceSamples) -> dict:
    """Median / 90th-percentile angle errors (deg) on training and held-out samples.

    Against the observed (possibly noisy) directions the space trained on, and — as
    ``test_angle_error_clean_deg`` — the held-out error against the noise-free motion directions.
    """
    tr_med, tr_p90 = error_stats(angle_errors_deg(model, train))
    te_med, te_p90 = error_stats(angle_errors_deg(model, test))
    clean_med, clean_p90 = error_stats(angle_errors_deg(model, test.clean()))
    return {
        "train_angle_error_deg": tr_med,
        "train_angle_error_p90_deg": tr_p90,
        "test_angle_error_deg": te_med,
        "test_angle_error_p90_deg": te_p90,
        "test_angle_error_clean_deg": clean_med,
        "test_angle_error_clean_p90_deg": clean_p90,
        "train_samples": len(train),
        "test_samples": len(test),
        "n_params": model.n_params,
        "fit_seconds": model.fit_seconds,
    }
