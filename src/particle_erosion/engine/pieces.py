"""Contact pieces: the exact propagators of the linear spring-dashpot (normal and tangential,
with the drag rate), the Coulomb cap of Eq. 14, the times at which a piece ends (a new touch,
the contact's end, the face it slides off), the two-contact pieces (the coupled linear system
by its matrix exponential) and the ``paper`` and ``verlet`` sub-steps
(``docs/integrators.md``; their laws are :mod:`particle_erosion.contact.substep`'s, the
single-impact integrators').
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from particle_erosion.contact.face_pieces import end_room, face_piece_time_scalar, half_turn_tan
from particle_erosion.contact.propagator import normal_exit_phase
from particle_erosion.contact.propagator import normal_prop as _normal_prop
from particle_erosion.contact.propagator import tangential_prop as _tang_prop
from particle_erosion.contact.substep import (
    contact_force,
    damping_matrix,
    paper_substep,
    paper_work,
    spring_force,
    total_force,
    verlet_drift,
    verlet_exit_time,
    verlet_kick,
    verlet_work,
)
from particle_erosion.engine.layout import (
    CF_DRAG_RATE,
    CF_ETA_N,
    CF_ETA_T,
    CF_K_N,
    CF_K_T,
    CF_MAX_OVERLAP,
    CF_OVERLAP,
    CF_T_COL,
    CF_T_ONSET,
    CF_WORK_N,
    CF_WORK_T,
    FEAT_OVERLAP,
)
from particle_erosion.engine.numerics import NO_REFCOUNT, _expm
from particle_erosion.engine.onset import _set_constants
from particle_erosion.engine.wall_query import _before

INTEGRATOR_EXACT, INTEGRATOR_PAPER, INTEGRATOR_VERLET = 0, 1, 2
"""Codes of the contact integrators in the kernels (``Model.integrator``): the exact
propagators, or the sub-steps of :func:`_substep` (``paper``, ``verlet``)."""

INTEGRATOR_CODES = {"exact": INTEGRATOR_EXACT, "paper": INTEGRATOR_PAPER,
                    "verlet": INTEGRATOR_VERLET}
"""``contact.integrator``'s choices by their kernel code (the ``Stepper`` picks it)."""


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _keep_energy(i, s, y_old, y_new, v, mass, cf):
    """Slot ``s``'s normal spring energy change where its overlap is measured again on the
    contact feature (``y_old`` at the piece's end, ``y_new`` on the feature found there, 0
    where the contact is lost), given back to the kinetic energy by scaling the velocity and
    counted in the slot's normal work: a piece change makes and destroys no energy
    (``docs/integrators.md``, "Energy across pieces")."""
    jump = 0.5 * cf[i, s, CF_K_N] * (y_new * y_new - y_old * y_old)
    s2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
    if jump == 0.0 or not s2 > 0.0:
        return
    f = 1.0 - 2.0 * jump / (mass[i] * s2)
    if not f > 0.0:
        return
    g = math.sqrt(f)
    v[i, 0] *= g
    v[i, 1] *= g
    cf[i, s, CF_WORK_N] += jump


@njit(cache=True, error_model="numpy")
def _dissipation(m, k, eta, rate, y0, yd0, y1, yd1):
    """Dashpot work ``eta int y'^2 dt`` over a piece, from the oscillator's energy balance
    ``dE/dt = -(eta + m r) y'^2`` with ``E = m y'^2 / 2 + k y^2 / 2``."""
    total = eta + m * rate
    if total <= 0.0:
        return 0.0
    de = 0.5 * m * (yd1 * yd1 - yd0 * yd0) + 0.5 * k * (y1 * y1 - y0 * y0)
    return -eta * de / total


FRICTION_SLIP_TOLERANCE = 1e-9
"""Relative round-off within which a slipping particle's spring force counts as at the cap:
the slide goes on (the stretch left at the cap by the last slide, ``_capped_stretch``)."""

FRICTION_MIN_PIECE = 1e-2
"""Least fraction of a piece a mode of the Coulomb cap lasts once begun (1): where the
stick and slide rules each hand the state to the other at once (a switching point both
modes leave), the switch waits this long instead of cutting pieces of no length."""

FRICTION_SAMPLES = 16
"""Points per contact piece at which the Coulomb cap's switch (stick to slip, slip to stick,
the normal force's change of sign) is looked for before its bisection."""


@njit(cache=True, error_model="numpy")
def _tang_state(t, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd):
    """Tangential displacement and speed after ``t``: the spring-dashpot's (``ms`` NaN) or,
    sliding, ``w'' + rr w' = ms (y'' + rr y')`` (Coulomb's force ``-mu_f F_n sgn(w')`` with
    ``F_n = -m (y'' + rr y')``, ``ms = mu_f sgn(w')``), in closed form from the overlap's
    ``y``, ``yd`` at ``t``."""
    if ms != ms:
        return _tang_prop(t, w0, wd0, at, psi_t)
    amp = wd0 - ms * yd0
    if rr > 0.0:
        dec = math.exp(-rr * t)
        return w0 + amp * (-math.expm1(-rr * t) / rr) + ms * (y - y0), amp * dec + ms * yd
    return w0 + amp * t + ms * (y - y0), amp + ms * yd


@njit(cache=True, error_model="numpy")
def _friction_cut(hp, mu, kn, en, kt, et, mi, y0, yd0, w0, wd0, psi, om, at, psi_t, ms, sg, rr,
                  bisections):
    """First time in ``(0, hp]`` at which the Coulomb cap switches, else ``hp``: sticking
    (``ms`` NaN), when ``|F_t|`` exceeds ``mu max(F_n, 0)``; sliding (``ms = mu sg`` or 0
    while the normal force pulls, ``sg`` the slip's sign), when the slip stops or the normal
    force changes sign or the slip would no longer hold the spring at the cap (``_slip_rate``;
    ``docs/concave_contacts.md``)."""
    fn0 = kn * y0 + en * yd0
    lo = 0.0
    hi = -1.0
    for j in range(1, FRICTION_SAMPLES + 1):
        t = hp * j / FRICTION_SAMPLES
        y, yd = _normal_prop(t, y0, yd0, psi, om)
        w, wd = _tang_state(t, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        if _switched(mu, kn, en, kt, et, mi, psi, om, fn0, ms, sg, y, yd, w, wd):
            hi = t
            break
        lo = t
    if hi < 0.0:
        return hp
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        y, yd = _normal_prop(mid, y0, yd0, psi, om)
        w, wd = _tang_state(mid, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        if _switched(mu, kn, en, kt, et, mi, psi, om, fn0, ms, sg, y, yd, w, wd):
            hi = mid
        else:
            lo = mid
    return max(hi, FRICTION_MIN_PIECE * hp)


COULOMB_BISECTIONS = 200
"""Cap on the halvings of the bracket of an Eq. (14) wall piece's stick time and normal
force's change of sign (they stop at the double's resolution, about 60)."""


FN_SIGN_TIE = 1e-12
"""Relative size (1) of the normal force ``k_n y + eta_n y'``, against ``k_n |y| + |eta_n
y'|``, below which an Eq. (14) piece takes its sign from the force's rate instead (at the
onset without a dashpot, ``e_N = 1``, or where a piece was cut at the change of sign)."""


@njit(cache=True, error_model="numpy")
def _normal_force_sign(kn, en, y, yd, psi, om):
    """Sign (+-1) of the normal force ``k_n y + eta_n y'`` over the time just ahead: its own,
    or its rate's where it is within round-off of 0 (:data:`FN_SIGN_TIE`)."""
    fn = kn * y + en * yd
    if abs(fn) > FN_SIGN_TIE * (kn * abs(y) + abs(en * yd)):
        return 1.0 if fn > 0.0 else -1.0
    ydd = -2.0 * psi * yd - (om * om + psi * psi) * y
    return 1.0 if kn * yd + en * ydd >= 0.0 else -1.0


@njit(cache=True, error_model="numpy")
def _coulomb_mode(mu, kn, en, y0, yd0, wd0, psi, om, hp):
    """``(ms, sg, t_fn)`` of an Eq. (14) piece of at most ``hp`` starting at ``(y0, yd0)``
    with slip ``wd0``: ``ms = mu sg sgn(F_n)`` (``_tang_state``'s factor of the friction
    ``-mu |F_n| sg``, ``sg`` the slip's sign; 0 with no slip), and the time in ``(0, hp]`` at
    which the normal force ``k_n y + eta_n y'`` takes the other sign (once in a contact), else
    ``hp``: the piece is cut there (by bisection to the double's resolution)."""
    sn = _normal_force_sign(kn, en, y0, yd0, psi, om)
    sg = 0.0 if wd0 == 0.0 else (1.0 if wd0 > 0.0 else -1.0)
    ms = mu * sg * sn
    y, yd = _normal_prop(hp, y0, yd0, psi, om)
    if sn * (kn * y + en * yd) >= 0.0:
        return ms, sg, hp
    lo, hi = 0.0, hp
    for _ in range(COULOMB_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        y, yd = _normal_prop(mid, y0, yd0, psi, om)
        if sn * (kn * y + en * yd) >= 0.0:
            lo = mid
        else:
            hi = mid
    return ms, sg, hi


@njit(cache=True, error_model="numpy")
def _coulomb_stick(hp, wd0, ms, sg, rr, y0, yd0, psi, om):
    """Time in ``(0, hp]`` at which an Eq. (14) piece's slip stops (``sg w'`` falls to 0:
    ``_tang_state``, monotone under friction and drag), by bisection to the double's
    resolution; ``inf`` where it slides on through the piece or does not slip."""
    if sg == 0.0:
        return np.inf
    y, yd = _normal_prop(hp, y0, yd0, psi, om)
    if sg * _tang_state(hp, 0.0, wd0, 0.0, 0.0, ms, rr, y0, yd0, y, yd)[1] > 0.0:
        return np.inf
    lo, hi = 0.0, hp
    for _ in range(COULOMB_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        y, yd = _normal_prop(mid, y0, yd0, psi, om)
        if sg * _tang_state(mid, 0.0, wd0, 0.0, 0.0, ms, rr, y0, yd0, y, yd)[1] > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


@njit(cache=True, error_model="numpy")
def _coulomb_tang(t, w0, wd0, ms, rr, y0, yd0, psi, om, t_stick):
    """Tangential displacement and speed of an Eq. (14) piece after ``t``: sliding
    (``_tang_state``) until ``t_stick``, then at rest (no tangential force; the gas is at
    rest in such a piece or its forcing is added at the piece's end)."""
    s = min(t, t_stick)
    y, yd = _normal_prop(s, y0, yd0, psi, om)
    w, wd = _tang_state(s, w0, wd0, 0.0, 0.0, ms, rr, y0, yd0, y, yd)
    if t >= t_stick:
        return w, 0.0
    return w, wd


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _coulomb_corner(i, mi, mu, hs, ix, iy, nrm, y0p, y1p, knp, enp, v1x, v1y, cf):
    """Eq. (14) in a two-contact piece of length ``hs`` (its normal flow solved without
    tangential springs): at the piece's end each contact's friction impulse
    ``mu |int F_n dt| / m`` against its slip, at most stopping it, one contact after the
    other (first order in the piece); ``int F_n dt = k_n int y dt + eta_n (y_1 - y_0)`` with
    ``int y dt = y_0 hs - (ix, iy) . n`` (``(ix, iy)`` the centre's displacement integrated
    over the piece). Each contact's tangential work is the kinetic energy its impulse takes.
    Returns the velocity."""
    for s in range(2):
        n0, n1 = nrm[s, 0], nrm[s, 1]
        t0, t1 = -n1, n0
        int_y = y0p[s] * hs - (ix * n0 + iy * n1)
        dv = min(mu * abs(knp[s] * int_y + enp[s] * (y1p[s] - y0p[s])) / mi,
                 abs(v1x * t0 + v1y * t1))
        if v1x * t0 + v1y * t1 < 0.0:
            dv = -dv
        e0 = v1x * v1x + v1y * v1y
        v1x -= dv * t0
        v1y -= dv * t1
        cf[i, s, CF_WORK_T] -= 0.5 * mi * (v1x * v1x + v1y * v1y - e0)
    return v1x, v1y


@njit(cache=True, error_model="numpy")
def _slide_mode(mu, kn, en, kt, et, mi, psi, om, y0, yd0, w0, wd0):
    """``(ms, sg, w0)`` of a piece starting at ``(y0, yd0, w0, wd0)``: sliding (``ms = mu
    sg``, 0 while the normal force pulls; ``sg`` the slip's sign) where the particle slips,
    the spring-dashpot's force is at the cap ``mu max(F_n, 0)`` or beyond and would outgrow
    it (``_slip_rate``); else sticking (NaN), the stretch ``w0`` reset to the cap where the
    force is beyond it (a slide of no duration: at onset, the dashpot's alone)."""
    fn = kn * y0 + en * yd0
    cap = mu * max(fn, 0.0)
    force = abs(kt * w0 + et * wd0)
    if wd0 == 0.0 or force < cap * (1.0 - FRICTION_SLIP_TOLERANCE):
        return np.nan, 0.0, w0
    sg = 1.0 if wd0 > 0.0 else -1.0
    if _slip_rate(mu, kn, en, kt, et, mi, psi, om, y0, yd0, wd0) < 0.0:
        # at or over the cap but the cap outgrows the trial force: a slide of no duration,
        # the stretch reset to the cap, then the spring
        return np.nan, 0.0, _capped_stretch(mu, sg, kn, en, kt, et, y0, yd0, wd0)
    return (mu * sg if fn > 0.0 else 0.0), sg, w0


@njit(cache=True, error_model="numpy")
def _capped_stretch(mu, sg, kn, en, kt, et, y, yd, wd):
    """The spring's stretch after a slide: its force with the dashpot's at the cap,
    ``-k_t w - eta_t w' = -sg mu max(F_n, 0)``."""
    return (sg * mu * max(kn * y + en * yd, 0.0) - et * wd) / kt


@njit(cache=True, error_model="numpy")
def _switched(mu, kn, en, kt, et, mi, psi, om, fn0, ms, sg, y, yd, w, wd):
    fn = kn * y + en * yd
    if ms != ms:
        return abs(kt * w + et * wd) > mu * max(fn, 0.0)
    return (sg * wd <= 0.0 or (fn > 0.0) != (fn0 > 0.0)
            or _slip_rate(mu, kn, en, kt, et, mi, psi, om, y, yd, wd) < 0.0)


@njit(cache=True, error_model="numpy")
def _slip_rate(mu, kn, en, kt, et, mi, psi, om, y, yd, wd):
    """How fast the spring-dashpot's force would outgrow the cap were the slide to stop now
    (N/s): ``k_t |w'| - eta_t mu F_n / m - mu dF_n/dt``; the particle slides while it is not
    negative (Cundall and Strack's trial force, in continuous time)."""
    fn = kn * y + en * yd
    if fn <= 0.0:
        return kt * abs(wd)
    ydd = -2.0 * psi * yd - (om * om + psi * psi) * y
    return kt * abs(wd) - et * mu * fn / mi - mu * (kn * yd + en * ydd)


@njit(cache=True, error_model="numpy")
def _single_eval(hmax, y0, yd0, w0, wd0, psi, om, at, psi_t):
    """Slot 0's exact piece of at most ``hmax``, shortened to the overlap's return to zero:
    (h, ending, y1, yd1, w1, wd1, largest overlap inside)."""
    phi, t_exit = normal_exit_phase(y0, yd0, psi, om)
    ending = t_exit <= hmax
    hp = t_exit if ending else hmax
    y1, yd1 = _normal_prop(hp, y0, yd0, psi, om)
    if ending:
        y1 = 0.0
    w1, wd1 = _tang_prop(hp, w0, wd0, at, psi_t)
    t_star = (math.atan2(om, psi) - phi) / om
    peak = max(y1, 0.0)
    if 0.0 < t_star < hp:
        ys, _ = _normal_prop(t_star, y0, yd0, psi, om)
        peak = max(peak, ys)
    return hp, ending, y1, yd1, w1, wd1, peak


@njit(cache=True, error_model="numpy")
def _gap(x, y, vertex, px, py, fnx, fny, r):
    rx, ry = x - px, y - py
    if vertex:
        return math.hypot(rx, ry) - r
    return rx * fnx + ry * fny - r


@njit(cache=True, error_model="numpy")
def _touch_time(x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t, vertex, px,
                py, fnx, fny, r, h, bisections, touch_tol, ms, rr):
    """When slot 0's piece brings the surface to a new feature (``_touch_times``; sliding
    where ``ms`` is not NaN, ``_tang_state``); ``inf`` where it does not: touching it already
    (within ``touch_tol``) but moving away, and still moving away at the piece's end.

    Touching it already at the start is a touch at once (0) only where the centre moves
    towards it; moving away (a slot just ended there, or a corner's second face grazed), the
    touch is its return: after the gap's largest value (where its rate turns negative, by
    bisection), where the gap closes again (a touch at once there would open a slot with
    no overlap, moving away, ended at once: a piece of no length, repeated)."""
    lo, hi = 0.0, h
    receding = False
    if _gap(x0x, x0y, vertex, px, py, fnx, fny, r) <= 0.0:
        if _gap_rate(0.0, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t,
                     vertex, px, py, fnx, fny, ms, rr) <= 0.0:
            return 0.0
        if _gap_rate(h, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t,
                     vertex, px, py, fnx, fny, ms, rr) > 0.0:
            return np.inf
        for _ in range(bisections):
            mid = 0.5 * (lo + hi)
            if _gap_rate(mid, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t,
                         vertex, px, py, fnx, fny, ms, rr) > 0.0:
                lo = mid
            else:
                hi = mid
        y, yd = _normal_prop(lo, y0, yd0, psi, om)
        w, _ = _tang_state(lo, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        if _gap(x0x + (-(y - y0) * nx + (w - w0) * tx), x0y + (-(y - y0) * ny + (w - w0) * ty),
                vertex, px, py, fnx, fny, r) <= 0.0:
            return hi  # never parted beyond round-off: the touch is where it turns back
        hi = h
        receding = True
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        y, yd = _normal_prop(mid, y0, yd0, psi, om)
        w, _ = _tang_state(mid, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
        xx = x0x + (-(y - y0) * nx + (w - w0) * tx)
        yy = x0y + (-(y - y0) * ny + (w - w0) * ty)
        if _gap(xx, yy, vertex, px, py, fnx, fny, r) > 0.0:
            lo = mid
        else:
            hi = mid
    if receding or (_gap(x0x, x0y, vertex, px, py, fnx, fny, r) > 0.0 and hi > touch_tol * h):
        return hi
    return 0.0


@njit(cache=True, error_model="numpy")
def _gap_rate(t, x0x, x0y, nx, ny, tx, ty, y0, yd0, w0, wd0, psi, om, at, psi_t, vertex, px,
              py, fnx, fny, ms, rr):
    """The rate of :func:`_gap` to a feature at time ``t`` of slot 0's piece (sliding where
    ``ms`` is not NaN, ``_tang_state``)."""
    y, yd = _normal_prop(t, y0, yd0, psi, om)
    w, wd = _tang_state(t, w0, wd0, at, psi_t, ms, rr, y0, yd0, y, yd)
    vx, vy = -yd * nx + wd * tx, -yd * ny + wd * ty
    if not vertex:
        return vx * fnx + vy * fny
    rx = x0x + (-(y - y0) * nx + (w - w0) * tx) - px
    ry = x0y + (-(y - y0) * ny + (w - w0) * ty) - py
    d = math.hypot(rx, ry)
    return (vx * rx + vy * ry) / d if d > 0.0 else 0.0


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _pair_system(mi, h, nrm, y0, w0, kn, en, kt, et, rate, ux, uy, gvx, gvy, v0x, v0y, am, z0):
    """The linear system of one particle's two-contact piece (both normals frozen): fills
    ``am`` (5, 5) and ``z0``; returns the speed scale."""
    # the 2 x 2 stiffness and damping, summed over the two contacts (entries as scalars:
    # this helper allocates nothing)
    s00 = s01 = s10 = s11 = 0.0
    d00 = d01 = d10 = d11 = 0.0
    gx = 0.0
    gy = 0.0
    for s in range(2):
        n0, n1 = nrm[s, 0], nrm[s, 1]
        t0, t1 = -n1, n0
        s00 += kn[s] * (n0 * n0) + kt[s] * (t0 * t0)
        s01 += kn[s] * (n0 * n1) + kt[s] * (t0 * t1)
        s10 += kn[s] * (n1 * n0) + kt[s] * (t1 * t0)
        s11 += kn[s] * (n1 * n1) + kt[s] * (t1 * t1)
        d00 += en[s] * (n0 * n0) + et[s] * (t0 * t0)
        d01 += en[s] * (n0 * n1) + et[s] * (t0 * t1)
        d10 += en[s] * (n1 * n0) + et[s] * (t1 * t0)
        d11 += en[s] * (n1 * n1) + et[s] * (t1 * t1)
        gx += (kn[s] * y0[s]) * n0 - (kt[s] * w0[s]) * t0
        gy += (kn[s] * y0[s]) * n1 - (kt[s] * w0[s]) * t1
    d00 += mi * rate
    d11 += mi * rate
    gx = gx / mi + rate * ux + gvx
    gy = gy / mi + rate * uy + gvy
    scale = math.hypot(v0x, v0y) + h * math.hypot(gx, gy)
    if not scale > 0.0:
        scale = 1.0
    am[:, :] = 0.0
    am[0, 2] = 1.0
    am[1, 3] = 1.0
    hh, h1 = h * h / mi, h / mi
    am[2, 0], am[2, 1], am[3, 0], am[3, 1] = -s00 * hh, -s01 * hh, -s10 * hh, -s11 * hh
    am[2, 2], am[2, 3], am[3, 2], am[3, 3] = -d00 * h1, -d01 * h1, -d10 * h1, -d11 * h1
    am[2, 4] = gx * (h / scale)
    am[3, 4] = gy * (h / scale)
    z0[0] = 0.0
    z0[1] = 0.0
    z0[2] = v0x / scale
    z0[3] = v0y / scale
    z0[4] = 1.0
    return scale


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _pair_state(am, z0, frac, z, w5, e5, b5, t5, degree, norm_max, max_sq):
    """``z = exp(A frac) z0``."""
    for p in range(5):
        for q in range(5):
            w5[p, q] = am[p, q] * frac
    _expm(w5, e5, b5, t5, degree, norm_max, max_sq)
    for p in range(5):
        acc = 0.0
        for q in range(5):
            acc += e5[p, q] * z0[q]
        z[p] = acc


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _pair_gram(am, z0, frac, z, gram, w10, e10, b10, t10, degree, norm_max, max_sq):
    """``z(frac)`` and ``int_0^frac z z^T dtau`` of the two-contact piece's linear flow."""
    w10[:, :] = 0.0
    for p in range(5):
        for q in range(5):
            w10[p, q] = -am[p, q] * frac
            w10[p, 5 + q] = z0[p] * z0[q] * frac
            w10[5 + p, 5 + q] = am[q, p] * frac
    _expm(w10, e10, b10, t10, degree, norm_max, max_sq)
    for p in range(5):
        acc = 0.0
        for q in range(5):
            acc += e10[5 + q, 5 + p] * z0[q]
        z[p] = acc
        for q in range(5):
            acc = 0.0
            for m in range(5):
                acc += e10[5 + m, 5 + p] * e10[m, 5 + q]
            gram[p, q] = acc


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _half_turn_tan(k, q, tang):
    """``face_pieces.half_turn_tan`` of segments ``k`` and ``q``."""
    return half_turn_tan(tang[k, 0], tang[k, 1], tang[q, 0], tang[q, 1])


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _face_time(px, py, k, tx, ty, w0, wd0, at, psi_t, a, tang, length, end_vertex,
               v_in):
    """``face_pieces.face_piece_time(*face_rooms(...), ...)`` for the centre ``(px, py)`` on
    face ``k``, in the contact frame of tangent ``(tx, ty)``: the rooms by
    ``face_pieces.end_room``, the time by ``face_pieces.face_piece_time_scalar``."""
    rx, ry = px - a[k, 0], py - a[k, 1]
    along = rx * tang[k, 0] + ry * tang[k, 1]
    signed = -rx * tang[k, 1] + ry * tang[k, 0]
    height = abs(signed)
    side = 1.0 if signed >= 0.0 else -1.0
    room_start = np.inf
    room_end = np.inf
    prev = v_in[k]
    nxt = end_vertex[k]
    for end in range(2):
        q = prev if end == 0 else (nxt if nxt < a.shape[0] else -1)
        gap = along if end == 0 else length[k] - along
        if q >= 0:
            # the neighbour leaves the shared vertex along +t_q (end) or -t_q (start); it
            # bends towards the centre's side (a concave end) where that has t . n_side > 0
            rise = side * (tang[q, 1] * tang[k, 0] - tang[q, 0] * tang[k, 1])
            if end == 0:
                rise = -rise
            gap = end_room(gap, height, rise, tang[k, 0], tang[k, 1], tang[q, 0], tang[q, 1])
        if end == 0:
            room_start = gap
        else:
            room_end = gap
    c = 1.0 if tx * tang[k, 0] + ty * tang[k, 1] >= 0.0 else -1.0
    u0 = c * wd0
    ahead = 1.0 if u0 >= 0.0 else -1.0
    wf = ahead * c * w0
    speed = abs(u0)
    if ahead > 0.0:
        room_ahead, room_behind = room_end, room_start
    else:
        room_ahead, room_behind = room_start, room_end
    return face_piece_time_scalar(room_ahead, room_behind, wf, speed, at, psi_t)


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _best_new(fb, nf, fcont, r, touch_tol, need_over):
    """The deepest feature that continues no slot (``fcont == 0``), with an overlap above
    ``touch_tol r`` where ``need_over``; ties: ``contact_features`` order. -1 if none."""
    bf = -1
    for f in range(nf):
        if fcont[f] == 1 or (need_over and not fb[f, FEAT_OVERLAP] > touch_tol * r):
            continue
        if bf < 0 or fb[f, FEAT_OVERLAP] > fb[bf, FEAT_OVERLAP] or (
                fb[f, FEAT_OVERLAP] == fb[bf, FEAT_OVERLAP] and _before(fb, f, bf)):
            bf = f
    return bf


@njit(cache=True, error_model="numpy", **NO_REFCOUNT)
def _substep(i, paper, h_left, t_now, ux, uy, gvx, gvy, parts, con, model, ws):
    """One sub-step of the ``paper`` or ``verlet`` contact of particle ``i`` (of ``parts``
    and ``con``, the containers of :mod:`~particle_erosion.engine.state`, in the gas
    ``(ux, uy)`` under gravity ``(gvx, gvy)``, ``model`` the contact model): moves it,
    updates its slots' works, overlaps and stretches, sets ``endg[s]`` for slots whose overlap
    returned to zero, returns the sub-step's length. The features are found again by the caller.
    ``ws``: ``advance``'s per-contact scratch arrays (``nrm``, a 2 x 2 of normals, then the
    2-vectors ``act`` .. ``endg`` in the order below).

    The scheme's law is :mod:`particle_erosion.contact.substep`'s (the single-impact
    integrators call it too); this driver's own choices: the sub-step ``t_col / N`` from the
    exact onset, the drag rate frozen at onset (``CF_DRAG_RATE``), up to two contacts summed
    (their forces, and for ``verlet`` their dashpots in the 2x2 velocity solve), the ``verlet``
    contact ending at the drift's zero overlap (:func:`verlet_exit_time`), the ``paper``
    contact's constants set at its first sub-step with ``delta_n > 0``."""
    (nrm, act, forced, y0p, w0p, y1p, w1p, knp, enp, ktp, etp, vn0p, vt0p, fn0p, ft0p,
     endg) = ws
    x, v = parts.x, parts.v
    c_slots, c_steps, c_normal, c_stretch = con.slots, con.steps, con.normal, con.stretch
    c_v_in, c_n_in, c_x_in, cf = con.v_in, con.n_in, con.x_in, con.cf
    steps_per_contact = model.steps_per_contact
    mi = parts.mass[i]
    ns = c_slots[i]
    for s in range(2):
        act[s] = 1 if s < ns else 0
        endg[s] = 0
    if paper:  # constants and v_0 at the first sub-step with delta_n > 0
        for s in range(ns):
            if c_steps[i, s] == 0 and cf[i, s, CF_OVERLAP] > 0.0:
                _set_constants(i, s, v[i, 0], v[i, 1], c_normal[i, s, 0], c_normal[i, s, 1],
                               model.onset_floor if ns == 2 else 0.0, 0.0, parts, con, model)
                c_v_in[i, s, 0], c_v_in[i, s, 1] = v[i, 0], v[i, 1]
                c_n_in[i, s, 0], c_n_in[i, s, 1] = c_normal[i, s, 0], c_normal[i, s, 1]
                c_x_in[i, s, 0], c_x_in[i, s, 1] = x[i, 0], x[i, 1]
                cf[i, s, CF_T_ONSET] = t_now
                c_stretch[i, s, 0], c_stretch[i, s, 1] = 0.0, 0.0
                cf[i, s, CF_WORK_N], cf[i, s, CF_WORK_T] = 0.0, 0.0
                cf[i, s, CF_MAX_OVERLAP] = 0.0
    v0x, v0y = v[i, 0], v[i, 1]
    t_col = np.inf
    fcx0, fcy0, fcx1, fcy1 = 0.0, 0.0, 0.0, 0.0
    for s in range(2):
        nrm[s, 0], nrm[s, 1] = c_normal[i, s, 0], c_normal[i, s, 1]
        if act[s] == 0:
            y0p[s] = w0p[s] = knp[s] = enp[s] = ktp[s] = etp[s] = 0.0
            forced[s] = 0
            continue
        n0, n1 = nrm[s, 0], nrm[s, 1]
        t0, t1 = -n1, n0
        y0p[s] = cf[i, s, CF_OVERLAP]
        w0p[s] = c_stretch[i, s, 0] * t0 + c_stretch[i, s, 1] * t1
        forced[s] = 1 if (not paper or y0p[s] > 0.0) else 0
        if forced[s] == 1:
            knp[s], enp[s] = cf[i, s, CF_K_N], cf[i, s, CF_ETA_N]
            ktp[s], etp[s] = cf[i, s, CF_K_T], cf[i, s, CF_ETA_T]
        else:
            knp[s] = enp[s] = ktp[s] = etp[s] = 0.0
        t_col = min(t_col, cf[i, s, CF_T_COL])
        vn0p[s] = v0x * n0 + v0y * n1
        vt0p[s] = v0x * t0 + v0y * t1
        fn0p[s], ft0p[s] = contact_force(knp[s], enp[s], ktp[s], etp[s], y0p[s], w0p[s],
                                         vn0p[s], vt0p[s])
        if s == 0:
            fcx0, fcy0 = fn0p[s] * n0 + ft0p[s] * t0, fn0p[s] * n1 + ft0p[s] * t1
        else:
            fcx1, fcy1 = fn0p[s] * n0 + ft0p[s] * t0, fn0p[s] * n1 + ft0p[s] * t1
    h = min(h_left, t_col / steps_per_contact)
    rr = cf[i, 0, CF_DRAG_RATE]
    mr = mi * rr
    f0x, f0y = total_force(fcx0 + fcx1, fcy0 + fcy1, mi, mr, ux, uy, gvx, gvy, v0x, v0y)
    if paper:
        v1x, v1y, dxx, dxy = paper_substep(h, mi, f0x, f0y, v0x, v0y)
    else:
        vhx, vhy, dxx, dxy = verlet_drift(h, mi, f0x, f0y, v0x, v0y)
        cut = np.inf
        for s in range(2):
            if act[s] == 0 or not y0p[s] > 0.0:
                continue
            n0, n1 = nrm[s, 0], nrm[s, 1]
            if y0p[s] - (dxx * n0 + dxy * n1) <= 0.0:
                root = verlet_exit_time(y0p[s], vn0p[s], f0x * n0 + f0y * n1, mi)
                if root >= 0.0 and root < np.inf:
                    endg[s] = 1
                    y1p[s] = root
                    cut = min(cut, root)
        if cut < h:
            h = cut
        for s in range(2):
            if endg[s] == 1:
                endg[s] = 1 if y1p[s] <= h else 0
        vhx, vhy, dxx, dxy = verlet_drift(h, mi, f0x, f0y, v0x, v0y)
    for s in range(2):
        if act[s] == 0:
            y1p[s] = w1p[s] = 0.0
            continue
        n0, n1 = nrm[s, 0], nrm[s, 1]
        y1p[s] = 0.0 if endg[s] == 1 else y0p[s] - (dxx * n0 + dxy * n1)
        w1p[s] = w0p[s] + (dxx * -n1 + dxy * n0)
    if paper:
        for s in range(2):
            if act[s] == 1 and y1p[s] <= 0.0:
                endg[s] = 1
    else:
        c00, c01, c11 = 0.0, 0.0, 0.0
        fsx0, fsy0, fsx1, fsy1 = 0.0, 0.0, 0.0, 0.0
        for s in range(2):
            if act[s] == 0:
                continue
            n0, n1 = nrm[s, 0], nrm[s, 1]
            d00, d01, d11 = damping_matrix(enp[s], etp[s], n0, n1)
            c00 += d00
            c01 += d01
            c11 += d11
            fx, fy = spring_force(knp[s], ktp[s], y1p[s], w1p[s], n0, n1)
            if s == 0:
                fsx0, fsy0 = fx, fy
            else:
                fsx1, fsy1 = fx, fy
        v1x, v1y = verlet_kick(h, mi, mr, ux, uy, gvx, gvy, vhx, vhy, fsx0 + fsx1,
                               fsy0 + fsy1, c00, c01, c11)
    for s in range(2):
        if act[s] == 0:
            continue
        n0, n1 = nrm[s, 0], nrm[s, 1]
        t0, t1 = -n1, n0
        vn1 = v1x * n0 + v1y * n1
        vt1 = v1x * t0 + v1y * t1
        if forced[s] == 1:
            if paper:
                dwn = paper_work(h, fn0p[s], vn0p[s], vn1)
                dwt = paper_work(h, ft0p[s], vt0p[s], vt1)
                peak = y0p[s]
            else:
                fn1, ft1 = contact_force(knp[s], enp[s], ktp[s], etp[s], y1p[s], w1p[s], vn1,
                                         vt1)
                dwn = verlet_work(h, fn0p[s], vn0p[s], fn1, vn1)
                dwt = verlet_work(h, ft0p[s], vt0p[s], ft1, vt1)
                peak = y1p[s]
            cf[i, s, CF_WORK_N] += dwn
            cf[i, s, CF_WORK_T] += dwt
            cf[i, s, CF_MAX_OVERLAP] = max(cf[i, s, CF_MAX_OVERLAP], peak)
            c_steps[i, s] += 1
        c_stretch[i, s, 0], c_stretch[i, s, 1] = w1p[s] * t0, w1p[s] * t1
        cf[i, s, CF_OVERLAP] = y1p[s]
    x[i, 0] += dxx
    x[i, 1] += dxy
    v[i, 0], v[i, 1] = v1x, v1y
    return h
