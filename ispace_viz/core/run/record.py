"""The per-step record of a run (:class:`Trajectory`) and the growable column stores the engine fills."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ispace_viz.core.rules import NO_ZONE_CLEARANCE

Array = np.ndarray


@dataclass
class Trajectory:
    """Per-step record of a run. Row k is the state at t[k] and the controls applied from it.

    The last row is the final state (its controls are what the law would apply there). Columns:
    t, x, y, phi, theta, v, sigma, beta, phi_rho (the tracked direction), S, clearance (signed
    distance to the closest zone, :data:`ispace_viz.core.rules.NO_ZONE_CLEARANCE` without zones),
    zone1, zone2 (closest zones, −1 if none), lam (blend weight of zone2).
    """

    t: Array
    x: Array
    y: Array
    phi: Array
    theta: Array
    v: Array
    sigma: Array
    beta: Array
    phi_rho: Array
    S: Array
    clearance: Array
    zone1: Array
    zone2: Array
    lam: Array
    end_reason: str = "running"

    ARRAYS = ("t", "x", "y", "phi", "theta", "v", "sigma", "beta", "phi_rho", "S", "clearance", "zone1", "zone2", "lam")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def as_dict(self) -> dict[str, Array]:
        return {k: getattr(self, k) for k in self.ARRAYS}

    @staticmethod
    def from_dict(d: dict[str, Array], end_reason: str) -> Trajectory:
        return Trajectory(**{k: np.asarray(d[k]) for k in Trajectory.ARRAYS}, end_reason=end_reason)

    def save(self, path: str) -> None:
        """Write ``.npz`` (arrays + end_reason) or ``.csv`` (one row per step, header line)."""
        cols = self.as_dict()
        if str(path).endswith(".csv"):
            data = np.stack([cols[k].astype(float) for k in self.ARRAYS], -1)
            np.savetxt(path, data, delimiter=",", header=",".join(self.ARRAYS), comments="", fmt="%.10g")
        else:
            np.savez(path, end_reason=np.array(self.end_reason), **cols)

    @staticmethod
    def load(path: str) -> Trajectory:
        with np.load(path, allow_pickle=False) as z:
            return Trajectory.from_dict({k: z[k] for k in Trajectory.ARRAYS}, str(z["end_reason"]))


def _dtype(key: str) -> type:
    return int if key.startswith("zone") else float


class RowRecorder:
    """One robot's record, one row per step (amortised O(1) appends; the scalar engine path).

    Rows wait as tuples and move into the columns in blocks of :attr:`BLOCK` (one numpy item
    assignment per value, 14 a step, cost more than the step's own arithmetic); :meth:`view`
    moves the waiting rows first, so it always shows every row appended.
    """

    BLOCK = 256

    def __init__(self, capacity: int = 1024) -> None:
        self.n = 0  # rows in the columns
        self.cols = {k: np.zeros(capacity, dtype=_dtype(k)) for k in Trajectory.ARRAYS}
        self._order = [self.cols[k] for k in Trajectory.ARRAYS]
        self._pending: list[tuple] = []

    def append_row(self, row: tuple) -> None:
        """Append one value per column, in the order of ``Trajectory.ARRAYS``."""
        pending = self._pending
        pending.append(row)
        if len(pending) >= self.BLOCK:
            self._flush()

    def append_block(self, block: Array) -> None:
        """Append the rows of an (m, 14) float block (the compiled rollout's, columns in the order of
        ``Trajectory.ARRAYS``): a few rows (the live loop's calls) wait as rows too, a long stretch
        goes into the columns at once."""
        pending = self._pending
        if len(block) >= self.BLOCK:  # a long stretch: straight into the columns
            self._flush()
            self._write(np.asarray(block, dtype=float))
            return
        pending.extend(block.tolist())
        if len(pending) >= self.BLOCK:
            self._flush()

    def last_row(self) -> tuple | list:
        """The last row appended (Trajectory.ARRAYS order); at least one row must be there."""
        if self._pending:
            return self._pending[-1]
        return tuple(a[self.n - 1] for a in self._order)

    def _flush(self) -> None:
        pending = self._pending
        if not pending:
            return
        self._write(np.array(pending, dtype=float).reshape(len(pending), len(self._order)))
        pending.clear()

    def _write(self, block: Array) -> None:
        n, m = self.n, len(block)
        cap = len(self._order[0])
        if n + m > cap:
            new = max(n + m, 2 * cap)
            for k, arr in self.cols.items():
                grown = np.zeros(new, dtype=arr.dtype)
                grown[:n] = arr[:n]
                self.cols[k] = grown
            self._order = [self.cols[k] for k in Trajectory.ARRAYS]
        for j, arr in enumerate(self._order):
            arr[n:n + m] = block[:, j]
        self.n = n + m

    def view(self) -> dict[str, Array]:
        self._flush()
        return {k: a[: self.n] for k, a in self.cols.items()}


class ColumnRecorder:
    """N robots' records as (T, N) columns; robot i's rows are 0 .. length[i] − 1 (the vector path)."""

    def __init__(self, n: int, capacity: int = 256) -> None:
        self.cols = {k: np.zeros((capacity, n), dtype=_dtype(k)) for k in Trajectory.ARRAYS}
        self.length = np.zeros(n, dtype=np.int64)

    def reserve(self, rows: int) -> None:
        cap = next(iter(self.cols.values())).shape[0]
        if rows > cap:
            new = max(rows, 2 * cap)
            for k, arr in self.cols.items():
                grown = np.zeros((new, arr.shape[1]), dtype=arr.dtype)
                grown[:cap] = arr
                self.cols[k] = grown

    def put(self, ids: Array, values: dict[str, Array | float]) -> None:
        """Write one row for robots ``ids`` (at their own next row) and advance their lengths."""
        rows = self.length[ids]
        self.reserve(int(rows.max()) + 1 if rows.size else 0)
        for k, v in values.items():
            self.cols[k][rows, ids] = v
        self.length[ids] = rows + 1

    def column(self, key: str, i: int) -> Array:
        return self.cols[key][: self.length[i], i].copy()


def final_row(t: float, pose, c: Any, i: int) -> dict[str, float]:
    """The final-state row of robot i (its controls taken from the i-th entry of the engine's Controls c)."""
    row = dict(t=t, x=pose[0], y=pose[1], phi=pose[2], theta=c.theta[i], v=c.v[i], sigma=c.sigma[i],
               beta=c.beta[i], phi_rho=c.phi_rho[i], S=c.S[i], lam=c.lam[i], clearance=NO_ZONE_CLEARANCE,
               zone1=-1, zone2=-1)
    if c.sample is not None:
        d1 = float(c.sample.d1[i])
        row.update(clearance=d1 if math.isfinite(d1) else NO_ZONE_CLEARANCE, zone1=c.sample.k1[i],
                   zone2=c.sample.k2[i])
    return row


@dataclass(frozen=True)
class LiveRecord:
    """A one-robot record taken in O(1) (``Episode.live_record``): the recorded rows as views (rows
    below the recorder's count are never written again, a grown recorder copies into new arrays),
    the current state, and the law that gives the final row's controls (a pure function of the
    state). Taking it is all a lock has to cover; :meth:`trajectory` copies outside it."""

    columns: dict[str, np.ndarray]
    t: float
    pose: tuple[float, float, float]
    beta: float
    law: Callable[[float, float, float, float, float], Any]
    end_reason: str

    def path(self) -> tuple[np.ndarray, np.ndarray]:
        """The (x, y) columns of :meth:`trajectory` — the recorded rows and the current pose — without
        the final row's controls (what the live trail draws between the status updates)."""
        return np.append(self.columns["x"], self.pose[0]), np.append(self.columns["y"], self.pose[1])

    def trajectory(self) -> Trajectory:
        row = final_row(self.t, self.pose, self.law(self.t, *self.pose, self.beta), 0)
        return Trajectory.from_dict({k: np.append(self.columns[k], row[k]) for k in Trajectory.ARRAYS},
                                    self.end_reason)
