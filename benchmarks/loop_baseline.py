"""The baseline of the field row: a straightforward per-point Python loop of the same maths.

This is what one writes first: for every point, for every ellipse, Eberly's distance by a plain
Newton loop on f(t), then the closest zones' Joukowski fields with ``cmath`` and the
boundary-layer blend (SPEC §3–4, with the three-zone weights at junctions). It is checked
against ``NavigationField.evaluate`` before it is timed, so the benchmark compares two
implementations of one result.
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from ispace_viz.core.field.navigation import NavigationField


def _distance(px: float, py: float, e) -> tuple[float, float, float]:
    """Signed distance to one security ellipse and the outward normal (world frame)."""
    c, s = math.cos(e.angle), math.sin(e.angle)
    lx = c * (px - e.center[0]) + s * (py - e.center[1])
    ly = -s * (px - e.center[0]) + c * (py - e.center[1])
    x0, y0, a, b = abs(lx), abs(ly), e.a, e.b
    t = max(a * x0 - a * a, b * y0 - b * b)
    for _ in range(100):
        f = (a * x0 / (t + a * a)) ** 2 + (b * y0 / max(t + b * b, 1e-300)) ** 2 - 1.0
        df = -2.0 * ((a * x0) ** 2 / (t + a * a) ** 3 + (b * y0) ** 2 / max(t + b * b, 1e-300) ** 3)
        if not (f > 0 and df < 0 and math.isfinite(f)):
            break
        step = -f / df
        t += step
        if step <= 1e-15 * (abs(t) + a * a):
            break
    xc = min(a * a * x0 / (t + a * a), a)
    if t + b * b > 1e-7 * b * b:
        yc = min(b * b * y0 / (t + b * b), b)
    else:
        yc = b * math.sqrt(max(0.0, 1.0 - (xc / a) ** 2))
    dist = math.hypot(x0 - xc, y0 - yc)
    d = -dist if (x0 / a) ** 2 + (y0 / b) ** 2 < 1.0 else dist
    nx, ny = xc / (a * a), yc / (b * b)
    norm = math.hypot(nx, ny) or 1.0
    nx, ny = math.copysign(nx / norm, 1.0 if lx >= 0 else -1.0), math.copysign(ny / norm, 1.0 if ly >= 0 else -1.0)
    return d, c * nx - s * ny, s * nx + c * ny


def _zone(z: complex, e, goal: complex, q: float | None) -> tuple[complex, complex]:
    """F and F' of one zone's field (SPEC §3)."""
    rot = cmath.exp(-1j * e.angle)
    c = math.sqrt(max(e.a * e.a - e.b * e.b, 0.0))
    r0 = 0.5 * (e.a + e.b)
    center = complex(*e.center)

    def zeta_of(w: complex) -> tuple[complex, complex]:
        s = cmath.sqrt(w - c) * cmath.sqrt(w + c)
        return 0.5 * (w + s), s

    zg, _ = zeta_of(rot * (goal - center))
    q = r0 / (r0 + abs(zg)) if q is None else q
    zeta, s = zeta_of(rot * (z - center))
    zeta_z = rot * zeta / s
    zeta_zz = -(rot * rot) * c * c / (2.0 * s**3)
    h = 1.0 / (zeta - zg) - q / zeta
    dh = -1.0 / (zeta - zg) ** 2 + q / zeta**2
    return -zeta_z * h, -(zeta_zz * h + zeta_z**2 * dh)


def loop_field(field: NavigationField, points: np.ndarray, q: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """ρ (N, 2) and J (N, 2, 2) of the blended field, one point at a time."""
    goal = complex(*field.goal)
    delta = field.boundary_layer
    rho = np.zeros((len(points), 2))
    jac = np.zeros((len(points), 2, 2))
    for i, (px, py) in enumerate(points.tolist()):
        z = complex(px, py)
        dists = sorted((*_distance(px, py, e), k) for k, e in enumerate(field.ellipses))
        d1, n1x, n1y, k1 = dists[0]
        F, dF = _zone(z, field.ellipses[k1], goal, q)
        r = [F.real, -F.imag]
        J = [[dF.real, -dF.imag], [-dF.imag, -dF.real]]
        if len(dists) > 1 and delta > 0 and d1 - dists[1][0] > -delta:
            # weights w_k = Π_{j≠k} s((d_j − d_k)/δ) over the three closest zones, normalised
            # (= the two-zone λ blend wherever the third zone is δ farther than the second)
            near = dists[:3]
            fields = []
            for _, _, _, k in near:
                Fk, dFk = _zone(z, field.ellipses[k], goal, q)
                fields.append(([Fk.real, -Fk.imag], [[dFk.real, -dFk.imag], [-dFk.imag, -dFk.real]]))
            ws, gs = [], []
            for k, (dk, nkx, nky, _) in enumerate(near):
                w, g = 1.0, [0.0, 0.0]
                for j, (dj, njx, njy, _) in enumerate(near):
                    if j == k:
                        continue
                    u = (dj - dk) / delta
                    uc = max(-1.0, min(u, 1.0))
                    sj = 0.5 + (3 * uc - uc**3) / 4
                    dsj = 0.75 * (1 - uc * uc) if abs(u) < 1 else 0.0
                    g = [g[0] * sj + w * dsj / delta * (njx - nkx), g[1] * sj + w * dsj / delta * (njy - nky)]
                    w *= sj
                ws.append(w)
                gs.append(g)
            W = sum(ws)
            gW = [sum(g[0] for g in gs), sum(g[1] for g in gs)]
            r = [0.0, 0.0]
            J = [[0.0, 0.0], [0.0, 0.0]]
            for (rk, Jk), w, g in zip(fields, ws, gs, strict=True):
                wt = w / W
                gwt = [(g[b] - wt * gW[b]) / W for b in range(2)]
                for a in range(2):
                    r[a] += wt * rk[a]
                    for b in range(2):
                        J[a][b] += wt * Jk[a][b] + rk[a] * gwt[b]
        if d1 < 0:
            r, J = [n1x, n1y], [[0.0, 0.0], [0.0, 0.0]]
        if abs(z - goal) < 1e-9:
            r, J = [0.0, 0.0], [[0.0, 0.0], [0.0, 0.0]]
        rho[i] = r
        jac[i] = J
    return rho, jac


def loop_zone_fields(field: NavigationField, points: np.ndarray,
                     q: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """ρ (N, K, 2) and J (N, K, 2, 2) of every zone's own field at every point, one pair at a time."""
    goal = complex(*field.goal)
    K = len(field.ellipses)
    rho = np.zeros((len(points), K, 2))
    jac = np.zeros((len(points), K, 2, 2))
    for i, (px, py) in enumerate(points.tolist()):
        z = complex(px, py)
        for k, e in enumerate(field.ellipses):
            F, dF = _zone(z, e, goal, q)
            rho[i, k] = (F.real, -F.imag)
            jac[i, k] = ((dF.real, -dF.imag), (-dF.imag, -dF.real))
    return rho, jac
