"""The compiled path's memory: the two-contact helpers allocate nothing and give the linear
pair's equation of motion and SciPy's exponentials, ``run_steps``' workspace carries nothing
from one call to the next, and the event buffer's blocks are recorded whole whether the table
keeps them or copies them."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from scipy.integrate import quad_vec  # noqa: E402
from scipy.linalg import expm  # noqa: E402

from particle_erosion.config import load_run_config  # noqa: E402
from particle_erosion.engine import kernels as kn  # noqa: E402
from particle_erosion.engine import stepper as sm  # noqa: E402
from particle_erosion.engine.layout import EVENT_FIELDS, EVENT_ROW  # noqa: E402
from particle_erosion.events import DERIVED_COLUMNS  # noqa: E402
from particle_erosion.simulation import Simulation  # noqa: E402

EXPM = (sm.EXPM_TAYLOR_DEGREE, sm.EXPM_SCALED_NORM, sm.EXPM_MAX_SQUARINGS)


def _pair_inputs(rng, m):
    """Two contacts per particle at random normals, with spring, damping, drag and gravity of
    a 40 um sand grain's magnitudes."""
    ang = rng.uniform(0.0, 2.0 * np.pi, (m, 2))
    normal = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    mass = rng.uniform(5e-11, 2e-10, m)
    return dict(mass=mass, h=rng.uniform(1e-9, 1e-8, m), normal=normal,
                y0=rng.uniform(0.0, 1e-6, (m, 2)), w0=rng.uniform(-1e-7, 1e-7, (m, 2)),
                k_n=rng.uniform(1e3, 1e5, (m, 2)), eta_n=rng.uniform(1e-6, 1e-4, (m, 2)),
                k_t=rng.uniform(1e3, 1e5, (m, 2)), eta_t=rng.uniform(1e-6, 1e-4, (m, 2)),
                rate=rng.uniform(0.0, 1e3, m), u=rng.uniform(-5.0, 5.0, (m, 2)),
                v0=rng.uniform(-80.0, 80.0, (m, 2)), gravity=np.array([0.3, -9.81]))


def _pair_acceleration(p, j, d, dv):
    """``d''`` of the pair's equation of motion (the sum of both slots' spring-dashpot forces
    along their frozen normals and tangents, drag and gravity) at displacement ``d`` and
    velocity ``dv`` from the piece's start."""
    n = p["normal"][j]
    force = np.zeros(2)
    for s in range(2):
        t = np.array([-n[s, 1], n[s, 0]])
        y, yd = p["y0"][j, s] - d @ n[s], -dv @ n[s]
        w, wd = p["w0"][j, s] + d @ t, dv @ t
        force += (p["k_n"][j, s] * y + p["eta_n"][j, s] * yd) * n[s]
        force -= (p["k_t"][j, s] * w + p["eta_t"][j, s] * wd) * t
    return force / p["mass"][j] - p["rate"][j] * (dv - p["u"][j]) + p["gravity"]


def test_two_contact_system_is_the_equation_of_motion_and_its_exponentials_scipys():
    """``_pair_system``'s matrix applied to a state is the pair's equation of motion written
    out force by force (in its scaled variables ``z = (d / (V h), d' / V, 1)`` and time ``t /
    h``), its ``z0`` the piece's start; ``_pair_state`` and ``_pair_gram`` (the 5 x 5 and
    10 x 10 exponentials, copied back by loops) are SciPy's ``expm`` (Pade) of the same
    matrix, and the Gram integral ``int_0^frac z z^T`` SciPy's quadrature of it."""
    rng = np.random.default_rng(7)
    m = 64
    p = _pair_inputs(rng, m)
    frac = rng.uniform(0.1, 1.0, m)
    am, z0, z, gram = np.full((5, 5), np.nan), np.full(5, np.nan), np.zeros(5), np.zeros((5, 5))
    w5, e5, b5, t5 = (np.full((5, 5), np.nan) for _ in range(4))
    w10, e10, b10, t10 = (np.full((10, 10), np.nan) for _ in range(4))
    for j in range(m):
        h = p["h"][j]
        scale = kn._pair_system(
            p["mass"][j], h, p["normal"][j], p["y0"][j], p["w0"][j], p["k_n"][j],
            p["eta_n"][j], p["k_t"][j], p["eta_t"][j], p["rate"][j], p["u"][j, 0],
            p["u"][j, 1], p["gravity"][0], p["gravity"][1], p["v0"][j, 0], p["v0"][j, 1], am,
            z0)
        assert scale > 0.0
        np.testing.assert_array_equal(z0[[0, 1, 4]], [0.0, 0.0, 1.0])
        np.testing.assert_allclose(z0[2:4] * scale, p["v0"][j], rtol=1e-15)
        for _ in range(3):  # the matrix against the forces, at random states
            zr = np.append(rng.normal(size=4), 1.0)
            d, dv = zr[0:2] * scale * h, zr[2:4] * scale
            want = np.concatenate([zr[2:4], _pair_acceleration(p, j, d, dv) * h / scale, [0]])
            got = am @ zr
            np.testing.assert_allclose(got, want, rtol=1e-10,
                                       atol=1e-12 * np.abs(want).max())
        z_ref = expm(am * frac[j]) @ z0
        kn._pair_state(am, z0, frac[j], z, w5, e5, b5, t5, *EXPM)
        np.testing.assert_allclose(z, z_ref, rtol=1e-12, atol=1e-13)
        kn._pair_gram(am, z0, frac[j], z, gram, w10, e10, b10, t10, *EXPM)
        np.testing.assert_allclose(z, z_ref, rtol=1e-12, atol=1e-13)
        if j < 4:
            gram_ref = quad_vec(lambda s, a=am: np.outer(expm(a * s) @ z0, expm(a * s) @ z0),
                                0.0, frac[j], epsabs=1e-14, epsrel=1e-12)[0]
            np.testing.assert_allclose(gram, gram_ref, rtol=1e-10, atol=1e-13)


def _cascade(parcels=300):
    cfg, _ = load_run_config("cascade", [f"injection.parcels={parcels}",
                                         "injection.parcel_rate=1e9", "run.trajectories=0"])
    return cfg


def test_the_run_workspace_carries_nothing_from_one_call_to_the_next():
    """``run_steps`` keeps its hot slots, lists, candidate stamps and ``advance``'s workspace
    from one call to the next: filling all of it with garbage between calls changes no event
    and no particle of the run."""
    ref = Simulation(_cascade())
    ref.run(max_steps=400)
    sim = Simulation(_cascade())
    calls = 0
    fused = sim._fused_steps

    def spoiled(k_max, next_out):
        nonlocal calls
        for arr in sim.stepper.run_ws:
            arr[...] = np.nan if arr.dtype.kind == "f" else 12345
        calls += 1
        return fused(min(k_max, 37), next_out)

    sim._fused_steps = spoiled
    sim.run(max_steps=400)
    assert calls > 5
    assert sim.state.step == ref.state.step == 400
    assert len(sim.events) == len(ref.events) > 50
    a, b = sim.events.columns(), ref.events.columns()
    oa = np.lexsort((a["particle"], a["t_onset"]))
    ob = np.lexsort((b["particle"], b["t_onset"]))
    for name in ("particle", "element", "t_onset", "t_end", "vx_out", "vy_out", "erosion"):
        np.testing.assert_array_equal(a[name][oa], b[name][ob], err_msg=name)
    np.testing.assert_array_equal(sim.p.x, ref.p.x)
    np.testing.assert_array_equal(sim.p.impacts, ref.p.impacts)


@pytest.mark.parametrize(("blocks", "size", "rows", "kept"),
                         [(1, 4, 3, True), (2, 2, 3, True), (8, 2, 3, False),
                          (1, 8192, 3, False)])
def test_event_blocks_are_recorded_whole_kept_or_copied(blocks, size, rows, kept):
    """Rows spread over the buffer's blocks are recorded in order with their derived columns;
    where they fill a quarter of the buffer or more the table keeps them and the run gets a
    new buffer, else they are copied. Either way, writing into the buffer the next call uses
    does not change them."""
    sim = Simulation(_cascade(40))
    sim.run()
    ref = {k: v.copy() for k, v in sim.events.columns().items()}
    assert len(ref["t_end"]) >= rows
    names = EVENT_ROW
    buf = np.full((blocks, EVENT_FIELDS, size), np.nan)
    flat = np.vstack([ref[k][:rows].astype(float) for k in names])
    for r in range(rows):
        buf[r // size, :, r % size] = flat[:, r]
    sim.stepper.ev = buf
    n0, impacts = len(sim.events), sim.p.impacts.copy()
    sim._record_event_rows(rows)
    assert (sim.stepper.ev is not buf) == kept
    assert sim.stepper.ev.shape == buf.shape
    sim.stepper.ev[:] = np.nan  # the next call's buffer
    got = sim.events.columns()
    assert len(sim.events) == n0 + rows
    for k in (*names, *DERIVED_COLUMNS):
        np.testing.assert_array_equal(got[k][n0:], ref[k][:rows], err_msg=k)
    np.testing.assert_array_equal(sim.p.impacts - impacts,
                                  np.bincount(ref["particle"][:rows], minlength=sim.p.n))


def test_advance_refuses_a_workspace_made_for_other_walls():
    """``advance`` carves its workspace by the wall tables' segment count: one made for another
    count is refused, not read past its end."""
    sim = Simulation(_cascade(40))
    n_seg = sim.stepper.tables["a"].shape[0]
    sim.stepper.adv_ws = kn.advance_workspace(n_seg - 1)
    with pytest.raises(ValueError, match="workspace"):
        for _ in range(200):  # until some particle takes the scalar path
            sim.step()
