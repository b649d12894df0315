"""The numba code behind the compiled range scan (:func:`ispace_viz.learn.scan.range_scan_compiled`).

Imported only when it is used (numba already loaded, or large work: ``scan._compiled``). The
kernel is a loop over poses × rays; the arithmetic of each ray and body is the element functions
of :mod:`ispace_viz.learn.scan_elements`, registered here with numba (``register_jitable``,
``error_model="numpy"``, no fastmath), so the numpy scanner's closed forms are written once.

numba's cache (``cache=True``) is keyed to this file only (numba issue 1833): the scanner drops
the cached kernel when scan_elements.py changed (:func:`ispace_viz.core.backend.kernels.drop_stale_cache`,
called before this module is imported).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import register_jitable

from ispace_viz.learn.scan_elements import ELEMENTS, box_exit, ellipse_first_hit, ellipse_origin, segment_hit

for _element in ELEMENTS:
    register_jitable(error_model="numpy")(_element)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def scan_kernel(poses, psi, bodies, W, D, walls, r_max, out):
    """Range scan of P poses (P, 3) along the Z angles psi (Z,), written to out (P, Z).

    bodies (K, 6): each obstacle body's [c_x, c_y, a, b, cos γ, sin γ]; walls (S, 4): each room
    wall's [start_x, start_y, e_x, e_y] (e = end − start). A pose inside the room [0, W] × [0, D]
    meets the walls through :func:`box_exit`, one outside through the S :func:`segment_hit`.
    Every distance is clipped to r_max (m). Per pose the bodies are the outer loop and the rays the
    inner one (a body's origin terms are computed once per pose; measured ~30% faster than rays
    outside); the minimum over walls and bodies does not depend on the order.
    """
    Z = psi.shape[0]
    K = bodies.shape[0]
    ux = np.empty(Z)
    uy = np.empty(Z)
    for i in range(poses.shape[0]):
        px = poses[i, 0]
        py = poses[i, 1]
        h = poses[i, 2]
        row = out[i]
        in_room = px >= 0.0 and px <= W and py >= 0.0 and py <= D
        for z in range(Z):
            ang = h + psi[z]
            ux[z] = math.cos(ang)
            uy[z] = math.sin(ang)
            if in_room:
                row[z] = box_exit(px, py, ux[z], uy[z], W, D)
            else:
                t = math.inf
                for s in range(walls.shape[0]):
                    v = segment_hit(px, py, ux[z], uy[z], walls[s, 0], walls[s, 1], walls[s, 2], walls[s, 3])
                    if v < t:
                        t = v
                row[z] = t
        for k in range(K):
            cx, cy, a, b, c, s = bodies[k, 0], bodies[k, 1], bodies[k, 2], bodies[k, 3], bodies[k, 4], bodies[k, 5]
            ox, oy, qc = ellipse_origin(px, py, cx, cy, a, b, c, s)
            for z in range(Z):
                v = ellipse_first_hit(ox, oy, qc, ux[z], uy[z], a, b, c, s)
                if v < row[z]:
                    row[z] = v
        for z in range(Z):
            if not row[z] < r_max:
                row[z] = r_max
