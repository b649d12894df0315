"""The field's element functions: one point, one boundary, on Python floats and complex numbers.

Each function is one formula of the field at a single point, written once: Eberly's closest
boundary point (docs/maths.md §Several zones), a zone's and a wall's F and F′ (docs/maths.md
§One zone's field, §Walls), the boundary-layer blend and the junction weights (docs/maths.md
§Several zones). The scalar twins (:mod:`ispace_viz.core.scalar.field`) call them as they are;
the compiled kernels (:mod:`ispace_viz.core.backend._numba_kernels`,
:mod:`ispace_viz.core.backend._numba_junction`) are loops over arrays that call the same functions,
compiled by numba (registered there, ``error_model="numpy"``, no fastmath: no reassociation, no
fused multiply-add). Each function names the numpy reference it is the per-element form of. This
module imports neither numba nor numpy.

Why one source gives the same bits both ways (CPython 3.11): numba compiles a float or complex
operator to the IEEE operations CPython performs — a complex product as (ac − bd, ad + bc), a
quotient by CPython's Smith division, a float operand promoted to complex(x, 0.0) as CPython
promotes it — and its ``cmath.sqrt`` (numpy's algorithm, which scales by powers of two only)
rounds like CPython's on finite arguments of normal size. tests/core/test_elements.py checks
compiled against Python, bit for bit, signs of zero included.

Division by zero is the one difference, and the callers handle it: in Python any division by
zero raises ZeroDivisionError; compiled, a float division gives inf/nan (``error_model="numpy"``)
while a complex division still raises. The scalar twins turn the exception into
``FastPathUnavailable`` (that step falls back to the vectorized kernel); the compiled kernels catch
it and write NaN where numpy writes inf/nan, values its callers replace (inside a zone, at the goal).
"""

from __future__ import annotations

import cmath
import math

#: Newton's iteration cap in :func:`closest_local` (eberly._closest_local's; its stopping rule
#: NEWTON_STOP is passed in, as the vectorized code passes it).
NEWTON_ITERATIONS = 40

#: Newton stops right after a step below this fraction of t + a² (> 0): convergence is quadratic, so
#: the error left after such a step is ~1e-16 relative (measured: ≤ 1e-13 against iterating to a
#: 1e-15 step), and the last, merely confirming iteration is saved. (Defined here, beside the
#: iteration, so that the vectorized and the scalar code read one constant.)
NEWTON_STOP = 1e-8

#: Points closer than this to the goal get ρ = 0, J = 0 (ρ is singular there; never evaluated).
GOAL_GUARD_M = 1e-9


def closest_local(x0: float, y0: float, a: float, b: float, newton_stop: float) -> tuple[float, float]:
    """Eberly's closest boundary point for x0, y0 ≥ 0 in the ellipse's frame (a ≥ b > 0; docs/maths.md §Several zones).

    The per-element ``eberly._closest_local``: the same Newton iteration on
    H(t) = (f + 1)^(−1/2) − 1 from the same start, the same stopping rule (a step below
    ``newton_stop``·(t + a²)) and cap; bit for bit the same wherever the arguments are finite. At
    a circle's exact centre (t + a² = 0) Python raises ZeroDivisionError; compiled, the NaN iterate
    ends where the reference ends, at the centre's closest point (0, b).
    """
    ax, by = a * x0, b * y0
    a2, b2 = a * a, b * b
    # max/min as conditionals (the builtins cost more than the arithmetic here); see
    # eberly._closest_local for why this start lies left of the root
    t = by - b2
    t_hi = math.sqrt(ax * ax + by * by) - a2
    if t_hi > t:
        t = t_hi
    if 1e-300 > by:  # keeps every quotient of the iteration finite; the closest point uses y0 itself
        by = 1e-300
    for _ in range(NEWTON_ITERATIONS):
        da = t + a2
        db = t + b2
        if by > db:  # rounding can put t + b² below by (y0 ≈ 1e-17 inside the evolute)
            db = by
        ra = ax / da
        rb = by / db
        ra *= ra
        rb *= rb
        s1 = ra + rb  # f + 1
        # Newton on H: step = (f + 1)(√(f + 1) − 1) / (−f′/2), taken only where f > 0
        step = (s1 * (math.sqrt(s1) - 1.0)) / (ra / da + rb / db) if s1 > 1.0 else 0.0
        t = t + step
        if not step > newton_stop * (t + a2):
            break
    xc = a2 * x0 / (t + a2)
    if a < xc:
        xc = a
    if (t + b2) > 1e-7 * b2:
        yc = b2 * y0 / (t + b2)
        if b < yc:
            yc = b
    else:
        r = xc / a
        v = 1.0 - r * r
        yc = b * math.sqrt(v if v > 0.0 else 0.0)
        if x0 == 0.0 and y0 == 0.0:  # a circle's centre (compiled only): its closest points are (0, ±b)
            xc, yc = 0.0, b
    return xc, yc


def signed_distance_local(lx: float, ly: float, a: float, b: float, newton_stop: float
                          ) -> tuple[float, float, float]:
    """Signed distance (negative inside) and the unit outward normal at the closest boundary point,
    in the ellipse's frame: the per-element ``eberly._signed_distance_parts_numpy`` (bit for bit).

    The compiled kernels' distance, and the scalar twin's (``scalar.field.zone_distance``).
    """
    x0 = abs(lx)
    y0 = abs(ly)
    xc, yc = closest_local(x0, y0, a, b, newton_stop)
    qa = x0 / a
    qa *= qa
    qb = y0 / b
    qb *= qb
    qa += qb
    qa -= 1.0  # < 0 strictly inside
    ex = x0 - xc
    ey = y0 - yc
    ex *= ex
    ey *= ey
    ex += ey
    d = math.copysign(math.sqrt(ex), qa)
    nx = xc / (a * a)
    ny = yc / (b * b)
    norm = nx * nx
    norm += ny * ny
    norm = math.sqrt(norm)
    if not norm > 0.0:
        norm = 1.0
    nx /= norm
    ny /= norm
    # back into the point's quadrant; on the major axis (ly = ±0) the +y closest point
    nx = math.copysign(nx, lx)
    ny = math.copysign(ny, ly)
    if ly == 0.0:
        ny = abs(ny)
    return d, nx, ny


def zone_field(z: complex, center: complex, rot: complex, c: float, zeta_goal: complex, q: float
               ) -> tuple[complex, complex, complex, complex]:
    """F, F′ of one zone's field at z, with ζ and ζ − ζ_g (docs/maths.md §One zone's field, paper eq 8–10).

    The per-element ``zones._zone_derivatives_numpy`` in Python's complex arithmetic: the Joukowski
    map w = e^{−iγ}(z − o), ζ = (w + √(w − c)·√(w + c))/2, W = log(ζ − ζ_g) − q log ζ, F = −dW/dz.
    (numpy's complex loops round differently: SIMD products, the C library's square root; ~1e-15.)
    Divides by s = √(w − c)·√(w + c) (zero at a focal point and at a circle's centre), by ζ − ζ_g
    (the goal's image) and by ζ: a ZeroDivisionError there, compiled too.
    """
    w = rot * (z - center)
    s = cmath.sqrt(w - c) * cmath.sqrt(w + c)
    zeta = 0.5 * (w + s)
    inv_s = 1.0 / s
    zeta_z = rot * zeta * inv_s
    zeta_zz = -(rot * rot) * c * c * (0.5 * inv_s * inv_s * inv_s)
    u = zeta - zeta_goal
    inv_u = 1.0 / u
    inv_zeta = 1.0 / zeta
    h = inv_u - q * inv_zeta
    dh = q * inv_zeta * inv_zeta - inv_u * inv_u
    F = -zeta_z * h
    dF = -(zeta_zz * h + zeta_z * zeta_z * dh)
    return F, dF, zeta, u


def wall_field(z: complex, goal: complex) -> tuple[complex, complex]:
    """F = −1/(z − g) and F′ = 1/(z − g)² of a wall's field, the goal's own sink W = log(z − g)
    (docs/maths.md §Walls; the per-element ``walls.wall_field``). A ZeroDivisionError at the goal."""
    u = 1.0 / (z - goal)
    return -u, u * u


def rho_jacobian(F: complex, dF: complex) -> tuple[float, float, float, float, float, float]:
    """ρ = conj(F) and J = [[Re F′, −Im F′], [−Im F′, −Re F′]] as (ρ_x, ρ_y, J00, J01, J10, J11)
    (docs/maths.md §One zone's field; the per-element ``zones.rho_and_jacobian``)."""
    j01 = -dF.imag
    return F.real, -F.imag, dF.real, j01, j01, -dF.real


def smoothstep(u: float) -> tuple[float, float]:
    """s(u) = ½ + (3u − u³)/4 on |u| ≤ 1 (0 below, 1 above) and s′(u) (docs/maths.md §Several zones; the per-element
    ``junction.smoothstep``, u³ as u·u·u)."""
    uc = -1.0 if u < -1.0 else (1.0 if u > 1.0 else u)
    return 0.5 + (3.0 * uc - uc * uc * uc) / 4.0, (0.75 * (1.0 - uc * uc) if abs(u) < 1.0 else 0.0)


def blend_pair(F1: complex, dF1: complex, F2: complex, dF2: complex, u: float, delta: float, dnx: float,
               dny: float) -> tuple[float, float, float, float, float, float, float]:
    """The two closest boundaries' fields blended across the boundary layer at one point
    (docs/maths.md §Several zones).

    λ = s(u) with u = (d₁ − d₂)/δ, ρ = (1 − λ)ρ₁ + λρ₂ and J = (1 − λ)J₁ + λJ₂ + (ρ₂ − ρ₁)∇λᵀ,
    ∇λ = s′(u)/δ · (n₁ − n₂) with (dnx, dny) = n₁ − n₂; F₁, F′₁ and F₂, F′₂ the two boundaries'
    fields. Returns (ρ_x, ρ_y, J00, J01, J10, J11, λ), in the operations of
    ``junction._blend_closest_numpy``.
    """
    lam, dlam = smoothstep(u)
    gs = dlam / delta
    gx = gs * dnx
    gy = gs * dny
    rx, ry = F1.real, -F1.imag
    r2x, r2y = F2.real, -F2.imag
    om = 1.0 - lam
    drx, dry = r2x - rx, r2y - ry
    j01 = -dF1.imag
    j01_2 = -dF2.imag
    return (om * rx + lam * r2x, om * ry + lam * r2y,
            om * dF1.real + lam * dF2.real + drx * gx, om * j01 + lam * j01_2 + drx * gy,
            om * j01 + lam * j01_2 + dry * gx, om * -dF1.real + lam * -dF2.real + dry * gy, lam)


def junction_factor(wk: float, gx: float, gy: float, dj: float, dk: float, dnx: float, dny: float, delta: float
                    ) -> tuple[float, float, float]:
    """One factor of a junction weight w_k = Π_{j≠k} s((d_j − d_k)/δ) (docs/maths.md §Several zones): (w_k, ∇w_k) times
    boundary j's factor, with (dnx, dny) = n_j − n_k; in ``junction._junction_weights_numpy``'s order."""
    s, ds = smoothstep((dj - dk) / delta)
    f = wk * ds / delta
    return wk * s, gx * s + f * dnx, gy * s + f * dny


def junction_weight(wk: float, gx: float, gy: float, W: float, gWx: float, gWy: float
                    ) -> tuple[float, float, float]:
    """A junction weight normalised: w_k/W and its gradient (∇w_k − (w_k/W)∇W)/W, W = Σ w."""
    wt = wk / W
    return wt, (gx - wt * gWx) / W, (gy - wt * gWy) / W


def junction_term(F: complex, dF: complex, wt: float, gwx: float, gwy: float
                  ) -> tuple[float, float, float, float, float, float]:
    """Boundary k's term of the junction blend: w ρ_k and w J_k + ρ_k ∇wᵀ (w = w_k/W, ∇w = (gwx, gwy);
    ρ_k, J_k from its field F, F′), as (ρ_x, ρ_y, J00, J01, J10, J11) to add in boundary order."""
    rkx, rky = F.real, -F.imag
    return (wt * rkx, wt * rky, wt * dF.real + rkx * gwx, wt * -dF.imag + rkx * gwy,
            wt * -dF.imag + rky * gwx, wt * -dF.real + rky * gwy)


#: Every element function, for the compiled kernels to register with numba.
ELEMENTS = (closest_local, signed_distance_local, zone_field, wall_field, rho_jacobian, smoothstep, blend_pair,
            junction_factor, junction_weight, junction_term)
