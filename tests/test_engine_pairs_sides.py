"""Pair contacts with domain sides of kind ``wall`` and ``symmetry`` (docs/pair_contacts.md,
"Sides"): a ``wall`` side is a wall as a ``[[walls]]`` polyline on the same line is; a
``symmetry`` side mirrors a body only once its pair contacts have ended."""

from __future__ import annotations

import numpy as np

from particle_erosion import granular as gr
from particle_erosion.config import CaseConfig

D = 20e-6
RHO = 2650.0
PAIR_E = 0.9


def _box(bottom: str, walls: list, top: str = "outlet") -> CaseConfig:
    """A vacuum box ``x`` in [-1, 1] mm, ``y`` in [0, 1] mm, 20 um quartz, pair ``e = 0.9``."""
    return CaseConfig.model_validate({
        "domain": {"x": [-1.0e-3, 1.0e-3], "y": [0.0, 1.0e-3], "left": "outlet",
                   "right": "outlet", "bottom": bottom, "top": top},
        "gas": {"model": "vacuum"},
        "particles": {"density": RHO, "diameter": {"distribution": "constant", "value": D}},
        "injection": {"position": [0.0, 0.5e-3], "width": 0.1e-3, "velocity": [0.0, -10.0],
                      "parcels": 2},
        "contact": {"restitution": "0.6,0.8", "max_overlap_fraction": 0.1},
        "collisions": {"enabled": True, "restitution": f"{PAIR_E}",
                       "max_overlap_fraction": 0.1},
        "run": {"diameter_fraction_per_step": 0.25, "trajectories": 0},
        "walls": walls,
    })


def _column(n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A loose column falling at 10 m/s onto ``y = 0``: rebounds meet the particles coming."""
    rng = np.random.default_rng(11)
    y = 0.03e-3 + 1.3 * D * np.arange(n)
    return (np.column_stack([rng.uniform(-0.3, 0.3, n) * D, y]),
            np.column_stack([np.zeros(n), np.full(n, -10.0)]))


def _run(cfg: CaseConfig, x, v, t_end: float):
    sim = gr.pair_simulation(cfg, x, v)
    gr.run_to(sim, t_end, t_end)
    return sim


def test_a_wall_side_is_the_wall_a_polyline_on_its_line_is():
    x, v = _column()
    side = _run(_box("wall", []), x, v, 200e-6)
    line = _run(_box("outlet", [{"type": "polyline", "name": "plate",
                                 "points": [[-1.0e-3, 0.0], [1.0e-3, 0.0]]}]), x, v, 200e-6)
    a, b = side.events.columns(), line.events.columns()
    assert len(a["t_onset"]) >= 40   # every particle onto the side at least once
    for name in ("particle", "t_onset", "vx_in", "vy_in", "vx_out", "vy_out",
                 "work_normal", "work_tangential"):
        assert np.array_equal(a[name], b[name]), name
    pa, pb = side.stepper.pairs.table(), line.stepper.pairs.table()
    assert len(pa["t_onset"]) >= 20
    for name in pa:
        assert np.array_equal(pa[name], pb[name]), name
    assert np.array_equal(side.p.x, line.p.x) and np.array_equal(side.p.v, line.p.v)
    assert side.stepper.pairs.n_w + len(side.stepper.pairs.table()["t_onset"]) > 0


def test_a_symmetry_side_mirrors_a_body_only_after_its_pair_contact():
    """B at 2 m/s strikes A at rest, whose centre is 0.02 d below the symmetry side
    ``y = 1 mm``: A's centre crosses the side during the contact. The contact runs to its end
    (``e_N`` to round-off, momentum kept), then A is mirrored: it comes back at
    ``(1 + e) / 2`` of B's speed, below the side."""
    y_top = 1.0e-3
    speed = 2.0
    x = np.array([[0.0, y_top - 0.02 * D], [0.0, y_top - 1.05 * D]])
    v = np.array([[0.0, 0.0], [0.0, speed]])
    sim = gr.pair_simulation(_box("outlet", [], top="symmetry"), x, v)
    crossed_in_contact = False
    for _ in range(400):
        sim.step()
        pairs = sim.stepper.pairs
        if pairs.n_c and sim.p.x[0, 1] > y_top:
            crossed_in_contact = True
        if len(pairs.table()["t_onset"]) == 1 and not pairs.n_c and sim.p.v[0, 1] < 0.0:
            break
    t = sim.stepper.pairs.table()
    assert len(t["t_onset"]) == 1 and t["sub_stepped"][0] == 0
    n = np.array([t["normal_x"][0], t["normal_y"][0]])
    e_n = -(t["w_out_x"][0] * n[0] + t["w_out_y"][0] * n[1]) / (
        t["w_in_x"][0] * n[0] + t["w_in_y"][0] * n[1])
    assert abs(e_n - PAIR_E) < 1e-12
    va, vb = sim.p.v[0], sim.p.v[1]
    assert abs(va[1] + 0.5 * (1.0 + PAIR_E) * speed) < 1e-12 * speed   # mirrored once
    assert abs(vb[1] - 0.5 * (1.0 - PAIR_E) * speed) < 1e-12 * speed
    assert abs(va[0]) < 1e-12 * speed and abs(vb[0]) < 1e-12 * speed
    assert sim.p.x[0, 1] <= y_top
    assert crossed_in_contact   # the step ended once with A beyond the side, in contact


def test_a_symmetry_side_does_not_break_a_cluster_contact():
    """B from below and C from the left strike A at rest by the symmetry side at once (a
    three-body cluster, sub-stepped): A's centre crosses the side during the contacts. No
    contact makes energy, and the kinetic energy falls (mirroring A inside the cluster instead
    jumps it by twice its distance past the side into its partners: the energy grew 1.43-fold,
    one contact's normal work below zero)."""
    y_top = 1.0e-3
    x = np.array([[0.0, y_top - 0.02 * D], [0.0, y_top - 1.05 * D],
                  [-1.05 * D, y_top - 0.02 * D]])
    v = np.array([[0.0, 0.0], [0.0, 2.0], [2.0, 0.0]])
    sim = gr.pair_simulation(_box("outlet", [], top="symmetry"), x, v)
    m = sim.p.mass
    ke0 = 0.5 * float((m * (sim.p.v ** 2).sum(axis=1)).sum())
    crossed_in_contact = False
    for _ in range(300):
        sim.step()
        if sim.stepper.pairs.n_c and (sim.p.x[:, 1] > y_top).any():
            crossed_in_contact = True
    t = sim.stepper.pairs.table()
    ke1 = 0.5 * float((m * (sim.p.v ** 2).sum(axis=1)).sum())
    assert len(t["t_onset"]) >= 2 and t["sub_stepped"].any()
    assert (t["work_normal"] > 0.0).all()
    assert ke1 < ke0
    assert crossed_in_contact
