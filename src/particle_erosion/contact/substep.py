"""The ``paper`` and ``verlet`` contact sub-steps, each law written once.

One sub-step of length ``h`` moves a particle of mass ``m`` and velocity ``v`` under the sum
``F_c`` of its contacts' linear spring-dashpot forces, drag at the rate ``r`` toward the gas
velocity ``u`` and gravity ``g``. Each contact is seen in its own frame (normal ``n`` out of
the wall, tangent ``t = (-n_y, n_x)``), with overlap ``y``, tangential stretch ``w`` and the
velocity's components ``v_n = v . n``, ``v_t = v . t``; its force is
(:func:`contact_force`)

    f_n = k_n y - eta_n v_n,     f_t = -k_t w - eta_t v_t,     F = f_n n + f_t t.

``paper`` (Section VIII; :func:`paper_substep`, :func:`paper_work`): explicit Euler velocity
with the force at the start, trapezoidal displacement, work ``-h f(0) (v(0) + v(h)) / 2``:

    v' = v + (h / m) F(0),     dx = h (v + v') / 2.

``verlet`` (:func:`verlet_drift`, :func:`verlet_kick`, :func:`verlet_work`): half kick with the
force at the start, drift with the half-step velocity, then the second half kick with the
springs at the new position and the dashpots and drag at the end velocity, which is linear in it
and solved in closed form (the 2x2 system ``(I + a (C + m r I)) v' = v_h + a (S + m r u + m g)``
with ``a = h / 2m``, ``C = sum eta_n n n^T + eta_t t t^T`` (:func:`damping_matrix`) and ``S``
the springs' force); work by the trapezoidal rule of ``-f . v``. The sub-step that ends the
contact ends where the overlap, quadratic in ``h`` over the drift, returns to zero
(:func:`verlet_exit_time`).

The engine's sub-step (``engine.pieces._substep``, up to two contacts at once) and the
single-impact integrators (``contact.integrators.paper``, ``.verlet``) call these functions;
what differs between them is their drivers' choice (``docs/architecture.md``): where the
contact begins and ends, whether the drag rate is frozen at onset (the engine) or taken again
each step (the single-impact ``paper``), how the last sub-step is found (the engine's closed-form
root, the single-impact ``verlet``'s root search on :func:`verlet_drift`) and the sum over the
contacts.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def contact_force(k_n, eta_n, k_t, eta_t, y, w, v_n, v_t):
    """Normal and tangential force (N) of one linear spring-dashpot contact with overlap ``y``
    (m), stretch ``w`` (m) and velocity components ``v_n``, ``v_t`` (m/s)."""
    return k_n * y - eta_n * v_n, -k_t * w - eta_t * v_t


@njit(cache=True, error_model="numpy")
def total_force(fcx, fcy, mass, mr, ux, uy, gvx, gvy, vx, vy):
    """The force on the particle (N): contact force ``(fcx, fcy)``, drag ``m r (u - v)``
    (``mr = m r``, kg/s) and gravity ``m g``."""
    return fcx + mr * (ux - vx) + mass * gvx, fcy + mr * (uy - vy) + mass * gvy


@njit(cache=True, error_model="numpy")
def paper_substep(h, mass, fx, fy, vx, vy):
    """One ``paper`` sub-step with the force ``(fx, fy)`` (N) at its start: the end velocity
    (explicit Euler) and the displacement (trapezoidal), ``(v'x, v'y, dx, dy)``."""
    v1x = vx + (h / mass) * fx
    v1y = vy + (h / mass) * fy
    return v1x, v1y, h * (0.5 * (vx + v1x)), h * (0.5 * (vy + v1y))


@njit(cache=True, error_model="numpy")
def paper_work(h, f0, v0, v1):
    """Work (J) of one contact force component ``f0`` (N, at the start) over a ``paper``
    sub-step whose velocity component goes from ``v0`` to ``v1``: ``-h f0 (v0 + v1) / 2``."""
    return -h * f0 * (0.5 * (v0 + v1))


@njit(cache=True, error_model="numpy")
def verlet_drift(h, mass, fx, fy, vx, vy):
    """The ``verlet`` half kick with the force ``(fx, fy)`` at the start and the drift:
    ``(v_hx, v_hy, dx, dy)``."""
    vhx = vx + (0.5 * h / mass) * fx
    vhy = vy + (0.5 * h / mass) * fy
    return vhx, vhy, h * vhx, h * vhy


@njit(cache=True, error_model="numpy")
def verlet_exit_time(y0, v_n0, f_n, mass):
    """The ``h`` at which the overlap ``y0 - h v_n0 - h^2 f_n / 2m`` of the drift (``f_n`` the
    particle's force along the normal) returns to zero, by the root free of cancellation
    (negative or infinite where it does not)."""
    aa = 0.5 * f_n / mass
    disc = max(v_n0 * v_n0 + 4.0 * aa * y0, 0.0)
    return 2.0 * y0 / (v_n0 + math.sqrt(disc))


@njit(cache=True, error_model="numpy")
def damping_matrix(eta_n, eta_t, nx, ny):
    """One contact's dashpots ``eta_n n n^T + eta_t t t^T`` (kg/s): ``(c_xx, c_xy, c_yy)``."""
    tx, ty = -ny, nx
    return (eta_n * nx * nx + eta_t * tx * tx, eta_n * nx * ny + eta_t * tx * ty,
            eta_n * ny * ny + eta_t * ty * ty)


@njit(cache=True, error_model="numpy")
def verlet_kick(h, mass, mr, ux, uy, gvx, gvy, vhx, vhy, sx, sy, c00, c01, c11):
    """The ``verlet`` second half kick: the end velocity with the springs' force ``(sx, sy)``
    at the new position and the dashpots ``(c00, c01, c11)`` (:func:`damping_matrix`, summed
    over the contacts) and drag (``mr = m r``) at the end velocity, the 2x2 system solved in
    closed form."""
    a = 0.5 * h / mass
    rhx = vhx + a * ((sx + mr * ux) + mass * gvx)
    rhy = vhy + a * ((sy + mr * uy) + mass * gvy)
    m00 = 1.0 + a * (c00 + mr)
    m01 = a * c01
    m11 = 1.0 + a * (c11 + mr)
    det = m00 * m11 - m01 * m01
    return (m11 * rhx - m01 * rhy) / det, (m00 * rhy - m01 * rhx) / det


@njit(cache=True, error_model="numpy")
def verlet_work(h, f0, v0, f1, v1):
    """Work (J) of one contact force component over a ``verlet`` sub-step, the trapezoidal
    rule of ``-f v`` between its start ``(f0, v0)`` and end ``(f1, v1)``."""
    return -0.5 * h * (f0 * v0 + f1 * v1)


@njit(cache=True, error_model="numpy")
def spring_force(k_n, k_t, y, w, nx, ny):
    """The springs' part of one contact's force, ``k_n y n - k_t w t`` (N), in the frame of
    the normal ``(nx, ny)``: ``(fx, fy)``."""
    tx, ty = -ny, nx
    return (k_n * y) * nx - (k_t * w) * tx, (k_n * y) * ny - (k_t * w) * ty
