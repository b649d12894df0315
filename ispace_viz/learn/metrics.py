"""Metrics of a learned model: fit angle errors, and a replay against its teacher (SPEC §7)."""

from __future__ import annotations

import numpy as np

from ispace_viz.core.sim import Trajectory, heading_total_variation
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
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    poly = _decimate(np.asarray(path, dtype=float).reshape(-1, 2), spacing_m)
    if len(poly) == 1:
        return np.hypot(pts[:, 0] - poly[0, 0], pts[:, 1] - poly[0, 1])
    a, e = poly[:-1], np.diff(poly, axis=0)
    ee = np.maximum(np.einsum("sc,sc->s", e, e), 1e-18)
    out = np.empty(len(pts))
    for i in range(0, len(pts), BLOCK):
        p = pts[i:i + BLOCK, None, :]
        t = np.clip(np.einsum("msc,sc->ms", p - a, e) / ee, 0.0, 1.0)
        q = a + t[..., None] * e
        out[i:i + BLOCK] = np.sqrt(np.min(np.sum((p - q) ** 2, axis=-1), axis=1))
    return out


def path_deviation(replay: Trajectory, teacher: Trajectory) -> tuple[float, float]:
    """(mean, max) distance of the replay's points to the teacher's path, m."""
    d = point_to_path(np.column_stack([replay.x, replay.y]), np.column_stack([teacher.x, teacher.y]))
    return float(d.mean()), float(d.max())


def replay_metrics(replay: Trajectory, teacher: Trajectory) -> dict:
    """The replay-vs-teacher part of a model's summary (strict-JSON-safe)."""
    mean_dev, max_dev = path_deviation(replay, teacher)
    reached = replay.end_reason == "goal"
    cmin = float(np.min(replay.clearance)) if len(replay) else 0.0
    return {
        "mean_deviation": mean_dev,
        "max_deviation": max_dev,
        "reached_goal": bool(reached),
        "time_to_goal": float(replay.t[-1]) if reached else None,
        "end_reason": replay.end_reason,
        "entered_zone": bool(np.any(replay.clearance < 0)),
        "min_clearance": cmin if cmin < 1e8 else None,
        "heading_tv": heading_total_variation(replay.phi),
        "path_length": float(np.sum(np.hypot(np.diff(replay.x), np.diff(replay.y)))),
        "beta_flips": int(np.count_nonzero(np.diff(replay.beta) != 0)),
    }


def fit_metrics(model: GuidingModel, train: TraceSamples, test: TraceSamples) -> dict:
    """Median / 90th-percentile angle errors (deg) on training and held-out samples."""
    tr_med, tr_p90 = error_stats(angle_errors_deg(model, train))
    te_med, te_p90 = error_stats(angle_errors_deg(model, test))
    return {
        "train_angle_error_deg": tr_med,
        "train_angle_error_p90_deg": tr_p90,
        "test_angle_error_deg": te_med,
        "test_angle_error_p90_deg": te_p90,
        "train_samples": len(train),
        "test_samples": len(test),
        "n_params": model.n_params,
        "fit_seconds": model.fit_seconds,
    }
