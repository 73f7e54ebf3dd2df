"""Particle tracks (``[output.tracks]``): recorded between steps without changing the physics,
written as VTK polylines (tracks.vtp) whose points are the recorded positions."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from particle_erosion.cli import main
from particle_erosion.config import load_run_config
from particle_erosion.io.vtk import write_tracks
from particle_erosion.particles import ACTIVE, EXITED
from particle_erosion.runner import run_case
from particle_erosion.simulation import Simulation
from particle_erosion.tracks import TrackRecorder, polylines, track_ids

CASES = Path(__file__).parent / "cases"
PLATE = str(CASES / "plate.toml")
TRACKS = ["output.tracks.every=3", "output.tracks.sample=4", "output.tracks.particles=[5]"]


def simulate(case: str, sets: list[str]) -> Simulation:
    cfg, path = load_run_config(case, sets)
    sim = Simulation(cfg, path.parent)
    sim.run()
    return sim


@pytest.mark.parametrize("case, sets", [(PLATE, []), ("cascade", ["injection.parcels=20"])])
def test_tracks_do_not_change_the_physics(case, sets):
    """With tracks (every 3rd step: the compiled calls end there) the events, particles,
    trajectories and ledger are those of the run without."""
    plain = simulate(case, sets)
    tracked = simulate(case, sets + TRACKS)
    assert tracked.tracks.on and not plain.tracks.on
    assert len(tracked.tracks.step) > 5
    a, b = plain.events.columns(), tracked.events.columns()
    assert a["particle"].size > 0
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    for k in ("x", "v", "status", "impacts", "exit_side"):
        assert np.array_equal(getattr(plain.p, k), getattr(tracked.p, k)), k
    assert np.array_equal(np.array(plain.trajectories), np.array(tracked.trajectories),
                          equal_nan=True)
    assert plain.state.step == tracked.state.step and plain.state.time == tracked.state.time
    assert plain.state.ledgers == tracked.state.ledgers


def test_a_recorded_point_is_the_state_at_its_step():
    """The points of step 69 (a multiple of ``every``) are the positions and velocities of a
    run stopped at step 69, and no step between two multiples is recorded."""
    sim = simulate(PLATE, TRACKS)
    rec = sim.tracks.arrays()
    assert np.all(rec["step"] % 3 == 0) and np.all(np.diff(rec["step"]) == 3)
    cfg, path = load_run_config(PLATE, TRACKS)
    stop = Simulation(cfg, path.parent)
    stop.run(max_steps=69)
    row = int(np.flatnonzero(rec["step"] == 69)[0])
    ids = rec["ids"]
    assert np.array_equal(ids, [0, 2, 5, 7])
    assert rec["time"][row] == stop.state.time
    assert np.array_equal(rec["x"][row], stop.p.x[ids])
    assert np.array_equal(rec["v"][row], stop.p.v[ids])
    assert np.array_equal(rec["status"][row], stop.p.status[ids])
    assert np.any(rec["status"][row] == ACTIVE)


def data_arrays(piece: ET.Element) -> dict[str, np.ndarray]:
    out = {}
    for arr in piece.iter("DataArray"):
        dtype = np.int64 if arr.get("type") == "Int64" else float
        vals = np.array((arr.text or "").split(), dtype=dtype)
        comps = int(arr.get("NumberOfComponents", "1"))
        out[arr.get("Name")] = vals.reshape(-1, comps) if comps > 1 else vals
    return out


def test_tracks_vtp_holds_the_recorded_positions(tmp_path):
    """run writes tracks.vtp (only when tracks are asked for): it parses as VTK PolyData, one
    polyline per parcel, whose points are its injection point, then its recorded positions
    in the domain, then the first one after it left (or the last step's), with their times
    and velocities."""
    cfg, path = load_run_config(PLATE, TRACKS)
    res = run_case(cfg, tmp_path / "run", base_dir=path.parent, figures=False)
    sim = simulate(PLATE, TRACKS)  # the same run again, for its records
    root = ET.parse(res.files["tracks_vtp"]).getroot()
    assert root.get("type") == "PolyData"
    piece = root.find("PolyData/Piece")
    d = data_arrays(piece)
    rec = sim.tracks.arrays()
    assert rec["step"][-1] < sim.state.step  # the last step, 121, is not a recorded one
    for key, now in (("step", sim.state.step), ("time", sim.state.time)):
        rec[key] = np.append(rec[key], now)
    for key in ("x", "v", "status"):
        rec[key] = np.concatenate([rec[key], getattr(sim.p, key)[None, rec["ids"]]])
    n_lines = int(piece.get("NumberOfLines"))
    assert n_lines == rec["ids"].size == d["id"].size
    assert int(piece.get("NumberOfPoints")) == d["Points"].shape[0] == d["time_s"].size
    assert np.array_equal(d["connectivity"], np.arange(d["Points"].shape[0]))
    assert np.all(d["Points"][:, 2] == 0.0)
    starts = np.concatenate([[0], d["offsets"][:-1]])
    for c, (lo, hi) in enumerate(zip(starts, d["offsets"], strict=True)):
        pid = int(d["id"][c])
        q = int(np.flatnonzero(rec["ids"] == pid)[0])
        st = rec["status"][:, q]
        rows = np.flatnonzero(st == ACTIVE)
        left = rows[-1] + 1
        assert st[left] == EXITED  # (every tracked parcel of the plate leaves)
        rows = np.append(rows, left)
        want_x = np.vstack([sim.plan.position[pid], rec["x"][rows, q]])
        want_v = np.vstack([sim.plan.velocity[pid], rec["v"][rows, q]])
        np.testing.assert_array_equal(d["Points"][lo:hi, :2], want_x)
        np.testing.assert_array_equal(d["velocity_m_s"][lo:hi, :2], want_v)
        np.testing.assert_array_equal(d["time_s"][lo:hi],
                                      np.concatenate([[sim.plan.time[pid]], rec["time"][rows]]))
        np.testing.assert_array_equal(d["speed_m_s"][lo:hi], np.hypot(*want_v.T))
    plain = run_case(load_run_config(PLATE)[0], tmp_path / "plain", figures=False)
    assert "tracks_vtp" not in plain.files and not (tmp_path / "plain" / "tracks.vtp").exists()


def test_a_periodic_wrap_starts_a_new_polyline(tmp_path):
    """A parcel crossing a periodic side (a jump of the period) gets two polylines, neither
    drawn across the domain."""
    rec = TrackRecorder(np.array([0]), 1)
    status = np.array([ACTIVE], dtype=np.int8)
    for k, y in enumerate([0.7, 0.9, -0.9, -0.7]):
        rec.record(k + 1, 1.0 + k, np.array([[0.1 * k, y]]), np.array([[1.0, 2.0]]), status)
    lines = polylines(rec, np.array([0.5]), np.array([[-0.1, 0.5]]), np.array([[1.0, 2.0]]),
                      (None, 2.0))
    assert [ln["x"].shape[0] for ln in lines] == [3, 2]
    assert np.array_equal(lines[1]["x"][:, 1], [-0.9, -0.7])
    path = write_tracks(tmp_path / "t.vtp", lines)
    d = data_arrays(ET.parse(path).getroot().find("PolyData/Piece"))
    assert np.array_equal(d["offsets"], [3, 5]) and np.array_equal(d["id"], [0, 0])


def test_track_ids_sample_evenly_and_add_the_chosen():
    assert np.array_equal(track_ids(1, 3, [], 9), [0, 4, 8])
    assert np.array_equal(track_ids(1, 2, [3, 3], 9), [0, 3, 8])
    assert np.array_equal(track_ids(1, 50, [], 4), [0, 1, 2, 3])
    assert track_ids(1, 0, [], 4).size == 0


@pytest.mark.parametrize("setting, words", [
    ("output.tracks.particles=[8]", ["output.tracks.particles", "8", "[0, 7]"]),
    ("output.tracks.every=0", ["output.tracks.every", "0"]),
    ("output.tracks.sample=-1", ["output.tracks.sample", "-1"])])
def test_bad_tracks_settings_are_one_line_errors(setting, words, capsys, tmp_path):
    rc = main(["run", PLATE, "--quiet", "--no-figures", "--out", str(tmp_path / "o"),
               "--set", setting])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], lines[0]
