"""Input guards (issue 16, defects 1, 2, 4, 5, 6 and 9): what a new user's mistakes get.

Each is refused in one line naming the key or option, with exit status 2 and no traceback
(or, for a run that ends with particles in error, exit status 1 and a line saying so).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import tracemalloc
from pathlib import Path

import h5py
import numpy as np
import pytest

from particle_erosion import errors
from particle_erosion.cli import main
from particle_erosion.config import load_run_config
from particle_erosion.errors import InputError
from particle_erosion.injection import BYTES_PER_PARCEL, check_parcel_memory, plan_injection
from particle_erosion.sweep import MAX_RANGE_VALUES, MAX_SWEEP_IMPACTS, parse_range
from tests.test_run_cli import one_line_error

CASES = Path(__file__).parent / "cases"
PLATE = str(CASES / "plate.toml")
QUIET = ["--quiet", "--no-figures"]


def run_plate(capsys, tmp_path, *sets: str, status: int = 2) -> str:
    argv = ["run", PLATE, *QUIET, "--out", str(tmp_path / "out")]
    for s in sets:
        argv += ["--set", s]
    return one_line_error(capsys, argv, status)


def test_the_retired_numpy_backend_is_refused_naming_the_key(capsys, tmp_path):
    """``run.backend = "numpy"`` (the retired NumPy ensemble path) is a one-line error naming
    the key, the value and the one engine left; ``"numba"`` is still accepted."""
    line = run_plate(capsys, tmp_path, 'run.backend="numpy"')
    assert "run.backend" in line and "'numpy'" in line and '"numba"' in line, line
    cfg, _ = load_run_config(PLATE, ['run.backend="numba"'])
    assert cfg.run.backend == "numba"


# -- 1: a computed gas flow and open polyline walls ---------------------------------------------

def test_gas_flow_with_open_walls_is_refused(capsys, tmp_path):
    """The gas solver's walls are closed bodies: a flow through open polylines is refused,
    naming the key, the wall and what is allowed (before: the gas flowed through them)."""
    line = run_plate(capsys, tmp_path, 'gas.model="stagnant"', "gas.inlet_velocity=10.0")
    for w in ("gas.inlet_velocity", "'plate'", "closed", "inlet_velocity = 0"):
        assert w in line, line


def test_gas_flow_with_closed_walls_passes_the_check():
    cfg, _ = load_run_config(PLATE, ['gas.model="stagnant"', "gas.inlet_velocity=10.0",
                                     "walls.0.closed=true",
                                     "walls.0.points=[[0.0,0.0],[1e-4,0.0],[0.0,1e-4]]"])
    assert cfg.gas.inlet_velocity == 10.0


# -- 2: size guards -----------------------------------------------------------------------------

def test_a_billion_parcels_is_refused_before_allocating(capsys, tmp_path):
    line = run_plate(capsys, tmp_path, "injection.parcels=1000000000")
    for w in ("injection.parcels", "1000000000", "GiB", "available"):
        assert w in line, line


def test_parcels_beyond_the_memory_limit_are_refused(capsys, tmp_path, monkeypatch):
    """With 1 MiB available, 2000 parcels (4 MiB at BYTES_PER_PARCEL) do not fit."""
    monkeypatch.setattr(errors, "available_memory", lambda: 2**20)
    line = run_plate(capsys, tmp_path, "injection.parcels=2000")
    limit = 2**20 // 2 // BYTES_PER_PARCEL  # half the memory
    assert "injection.parcels: 2000" in line and f"at most {limit} parcels" in line, line
    check_parcel_memory(limit, 2**20)   # the limit itself fits


CLOSED_WALL = ["walls.0.closed=true", "walls.0.points=[[0.0, 0.0], [1e-4, 0.0], [0.0, 1e-4]]"]
GAS_FLOW = ['gas.model="stagnant"', "gas.inlet_velocity=10.0", *CLOSED_WALL]


def test_a_gas_grid_beyond_the_memory_limit_is_refused(capsys, tmp_path, monkeypatch):
    """With 1 MiB available, 64 x 64 cells (2.5 MiB at BYTES_PER_CELL) do not fit."""
    monkeypatch.setattr(errors, "available_memory", lambda: 2**20)
    line = run_plate(capsys, tmp_path, *GAS_FLOW, "gas.flow.cells=[64, 64]")
    assert "gas.flow.cells: [64, 64]" in line and "4096 cells" in line, line


def test_a_huge_gas_grid_is_refused(capsys, tmp_path):
    line = run_plate(capsys, tmp_path, *GAS_FLOW, "gas.flow.cell_size=1e-9")
    assert "gas.flow.cell_size: 1e-09" in line and "GiB" in line, line


def _setup_bytes(n: int) -> int:
    from particle_erosion.simulation import Simulation

    cfg, path = load_run_config(PLATE, [f"injection.parcels={n}"])
    tracemalloc.start()
    try:
        sim = Simulation(cfg, path.parent)
        used = tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
    del sim
    return used


def test_bytes_per_parcel_covers_what_a_run_s_set_up_allocates():
    """The estimate is at least the memory a run's set-up allocates per parcel (measured)."""
    per_parcel = (_setup_bytes(6000) - _setup_bytes(2000)) / 4000
    assert 0.0 < per_parcel <= BYTES_PER_PARCEL


@pytest.mark.parametrize("spec", ["5:90:0.000001", "5:90:1e-320", "5:90:0.085"])
def test_sweep_range_is_counted_before_it_is_built(spec):
    with pytest.raises(InputError) as err:
        parse_range(spec, "--angles", 0.0, 90.0, "deg")
    assert err.value.field == "--angles" and str(MAX_RANGE_VALUES) in err.value.allowed
    assert parse_range("5:90:0.09", "--angles", 0.0, 90.0, "deg").size <= MAX_RANGE_VALUES


def test_sweep_cli_refuses_a_huge_range(capsys, tmp_path):
    line = one_line_error(capsys, ["sweep", "--angles", "5:90:0.000001", "--out",
                                   str(tmp_path / "sw")])
    assert "--angles" in line and "8.5e+07 values" in line, line


def test_sweep_cli_refuses_too_many_angle_speed_pairs(capsys, tmp_path):
    """Each range within its cap, their product not: refused before any impact is run."""
    assert 900 <= MAX_RANGE_VALUES and 900 * 900 > MAX_SWEEP_IMPACTS
    line = one_line_error(capsys, ["sweep", "--angles", "0.1:90:0.1", "--speeds", "1:900:1",
                                   "--out", str(tmp_path / "sw")])
    assert "--angles x --speeds" in line and "900 x 900 impacts" in line, line
    assert str(MAX_SWEEP_IMPACTS) in line, line
    assert not (tmp_path / "sw").exists()


# -- 4: non-finite numbers, particles in error ---------------------------------------------------

@pytest.mark.parametrize(("setting", "key"), [
    ("gas.velocity=[nan, 0.0]", "gas.velocity.0"),
    ("injection.velocity=[inf, 0.0]", "injection.velocity.0"),
    ("injection.position=[-1.5e-3, nan]", "injection.position.1"),
    ("domain.x=[-inf, 1.5e-3]", "domain.x.0"),
    ("gas.gravity=[0.0, -inf]", "gas.gravity.1"),
    ("walls.0.points=[[nan, 0.0], [1e-4, 1e-4]]", "walls.0.points.0.0"),
    ("walls.0.repeat.pitch=[0.0, inf]", "walls.0.repeat.pitch.1"),
    ("contact.steps_per_contact=inf", "contact.steps_per_contact"),
    ("contact.lead_steps=nan", "contact.lead_steps"),
    ("erosion.span=inf", "erosion.span"),
    ('injection.mass_flow_rate="nan"', "injection.mass_flow_rate"),
    ('particles.diameter={distribution="lognormal", median=1e-5, sigma=0.5, max=inf}',
     "particles.diameter.max"),
])
def test_non_finite_numbers_are_refused_naming_the_key(capsys, tmp_path, setting, key):
    line = run_plate(capsys, tmp_path, setting)
    assert f"{key}: " in line and "finite" in line, line
    assert not (tmp_path / "out" / "run.h5").exists()


def test_nan_literal_in_a_case_file_is_refused(capsys, tmp_path):
    text = Path(PLATE).read_text().replace("velocity = [76.2, 0.0]", "velocity = [nan, 0.0]")
    assert "[nan, 0.0]" in text
    case = tmp_path / "nan.toml"
    case.write_text(text)
    line = one_line_error(capsys, ["run", str(case), *QUIET, "--out", str(tmp_path / "o")])
    assert "injection.velocity.0: nan" in line, line


BOX_AROUND_INJECTOR = ('walls.0={type="polyline", name="box", closed=true, points=[[-1.45e-3, '
                       '-0.5e-3], [-1.0e-3, -0.5e-3], [-1.0e-3, 0.9e-3], [-1.45e-3, 0.9e-3]]}')


OVERDAMPED = ("gas.model='stagnant'", "gas.viscosity=1e2", "gas.velocity=[76.2, 0.0]")
"""A gas 5 million times as viscous as air, carrying the parcels onto the plate: its drag
over-damps every contact (the kernels flag it, ``ERR_OVERDAMPED``)."""


def test_a_run_with_particles_in_error_exits_non_zero(capsys, tmp_path):
    """Parcels whose contacts the drag over-damps end in error: exit 1 and a line on stderr
    saying so."""
    rc = main(["run", PLATE, *QUIET, "--out", str(tmp_path / "o"),
               *(a for s in OVERDAMPED for a in ("--set", s))])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert "particle(s) ended in error" in err and "summary.txt" in err, err
    with h5py.File(tmp_path / "o" / "run.h5", "r") as f:
        assert f.attrs["status"] == "complete"
        n_err = int((f["particles/status"][...] == 4).sum())
    assert n_err > 0 and f"{n_err} particle(s)" in err


# -- 5: tracebacks that are now one line ---------------------------------------------------------

def test_binary_case_file(capsys, tmp_path):
    case = tmp_path / "binary.toml"
    case.write_bytes(b"\xff\xfe\x00\x81 not text")
    line = one_line_error(capsys, ["run", str(case), *QUIET, "--out", str(tmp_path / "o")])
    assert "binary.toml" in line and "not a text file" in line, line


@pytest.mark.parametrize(("points", "closed", "need"), [("[]", "false", 2),
                                                        ("[[0.0, 0.0]]", "false", 2),
                                                        ("[[0.0, 0.0], [1e-4, 0.0]]", "true", 3)])
def test_too_few_polyline_points(capsys, tmp_path, points, closed, need):
    line = run_plate(capsys, tmp_path, f"walls.0.points={points}", f"walls.0.closed={closed}")
    assert "walls.0" in line and "'plate'" in line and f"at least {need}" in line, line


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux's /proc")
def test_out_under_proc(capsys):
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", "/proc/x"])
    assert "--out" in line and "'/proc/x'" in line and "folder" in line, line


def test_out_under_a_file(capsys, tmp_path):
    afile = tmp_path / "afile.txt"
    afile.write_text("x")
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(afile / "sub")])
    assert "--out" in line and f"{afile} is a file" in line, line


def test_out_check_leaves_nothing_behind(capsys, tmp_path):
    """The --out check makes no folder for a case that is then refused."""
    out = tmp_path / "new" / "deeper"
    one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(out), "--set",
                            "injection.parcels=0"])
    assert not (tmp_path / "new").exists()


def test_os_error_of_another_command_is_one_line(capsys, tmp_path):
    afile = tmp_path / "afile.txt"
    afile.write_text("x")
    line = one_line_error(capsys, ["sweep", "--angles", "30", "--speeds", "50",
                                   "--no-figures", "--out", str(afile / "sub")])
    assert str(afile) in line, line


INTERRUPT_ON_IMPORT = textwrap.dedent("""
    import os, signal, sys

    class Interrupt:
        def find_spec(self, name, path=None, target=None):
            if name == MODULE:
                os.kill(os.getpid(), signal.SIGINT)
            return None

    sys.meta_path.insert(0, Interrupt())
    sys.argv = ["particle-erosion", "cases"]
    from particle_erosion.cli import run
    run()
""")


@pytest.mark.parametrize("module", ["numpy", "importlib.metadata"])
def test_ctrl_c_while_the_command_line_loads(module):
    """SIGINT while the CLI's modules load (NumPy; the package's version lookup): one line,
    exit 130, no traceback."""
    script = f"MODULE = {module!r}\n" + INTERRUPT_ON_IMPORT
    p = subprocess.run([sys.executable, "-c", script], capture_output=True,
                       text=True, timeout=120,
                       preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                       env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert p.returncode == 130, p
    assert "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines() == ["particle-erosion: interrupted while starting"]


def test_sigint_is_keyboard_interrupt_again_after_loading():
    import particle_erosion.cli  # noqa: F401

    assert signal.getsignal(signal.SIGINT) in (signal.default_int_handler, signal.SIG_IGN,
                                               signal.SIG_DFL)


def test_ctrl_c_before_the_run_loop(capsys, tmp_path, monkeypatch):
    """KeyboardInterrupt while the run is set up: exit 130, one line, no traceback."""
    from particle_erosion import simulation

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(simulation.Simulation, "__init__", interrupted)
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(tmp_path / "o")],
                          status=130)
    assert line == "particle-erosion: interrupted"


# -- 6: accepted though wrong -------------------------------------------------------------------

@pytest.mark.parametrize("value", ["2", "0.5", "0", "-0.1", "nan"])
def test_impact_max_overlap_must_be_below_half_the_diameter(capsys, value):
    line = one_line_error(capsys, ["impact", "--max-overlap", value])
    assert "--max-overlap" in line and "(0, 0.5)" in line, line


def test_impact_max_overlap_below_the_bound_runs(capsys):
    assert main(["impact", "--max-overlap", "0.3", "--json"]) == 0
    assert '"max_overlap_over_diameter"' in capsys.readouterr().out


def test_case_max_overlap_fraction_has_the_same_bound(capsys, tmp_path):
    line = run_plate(capsys, tmp_path, "contact.max_overlap_fraction=0.6")
    assert "contact.max_overlap_fraction: 0.6" in line and "0.5" in line, line


def test_wall_wholly_outside_the_domain(capsys, tmp_path):
    line = run_plate(capsys, tmp_path, "walls.0.points=[[1.0, 1.0], [2.0, 2.0]]")
    assert "walls['plate']" in line and "outside the domain" in line, line


def test_wall_on_the_domain_s_edge_is_inside(tmp_path, capsys):
    assert main(["run", PLATE, *QUIET, "--out", str(tmp_path / "o"), "--set",
                 "walls.0.points=[[1.5e-3, -1e-3], [1.5e-3, 1e-3]]"]) == 0


@pytest.fixture(scope="module")
def plate_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plate")
    assert main(["run", PLATE, *QUIET, "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("status", ["interrupted", "running"])
def test_compare_refuses_an_incomplete_run(capsys, tmp_path, plate_run, status):
    run = tmp_path / "run.h5"
    run.write_bytes((plate_run / "run.h5").read_bytes())
    with h5py.File(run, "r+") as f:
        f.attrs["status"] = status
    line = one_line_error(capsys, ["compare", str(run), "--no-figures", "--out",
                                   str(tmp_path / "c")])
    assert "incomplete" in line and repr(status) in line and "--allow-incomplete" in line
    assert main(["compare", str(run), "--no-figures", "--allow-incomplete", "--out",
                 str(tmp_path / "c")]) == 0


def test_compare_takes_a_complete_run(capsys, plate_run, tmp_path):
    assert main(["compare", str(plate_run), "--no-figures", "--out", str(tmp_path / "c")]) == 0


# -- 9: the injector line along any side -------------------------------------------------------

@pytest.mark.parametrize(("position", "velocity", "y_edge"), [
    ("[0.0, 1.0e-3]", "[0.0, -76.2]", 1.0e-3),     # along the top, downwards
    ("[0.0, -1.0e-3]", "[0.0, 76.2]", -1.0e-3),    # along the bottom, upwards
])
def test_injector_along_the_top_or_bottom(position, velocity, y_edge):
    cfg, _ = load_run_config(PLATE, [f"injection.position={position}",
                                     f"injection.velocity={velocity}",
                                     "injection.width=3.0e-3"])   # the whole side
    plan = plan_injection(cfg.injection, cfg.particles, cfg.run.seed)
    np.testing.assert_allclose(plan.position[:, 1], y_edge, rtol=0, atol=1e-18)
    assert np.all(np.abs(plan.position[:, 0]) <= 1.5e-3)


def test_injector_along_the_top_runs(capsys, tmp_path):
    out = tmp_path / "top"
    assert main(["run", PLATE, *QUIET, "--out", str(out), "--set",
                 "injection.position=[0.0, 1.0e-3]", "--set",
                 "injection.velocity=[0.0, -76.2]"]) == 0
    with h5py.File(out / "run.h5", "r") as f:
        assert f["events/particle"].size > 0


@pytest.mark.parametrize(("sets", "words"), [
    (["injection.position=[0.0, 1.0e-3]", "injection.velocity=[0.0, -76.2]",
      "injection.width=4e-3"], ["first end", "x = -0.002", "xmin = -0.0015"]),
    (["injection.position=[-1.5e-3, 0.9e-3]"], ["second end", "y = 0.0012", "ymax = 0.001"]),
    (["injection.position=[-1.6e-3, 0.0]"], ["first end", "x = -0.0016", "xmin = -0.0015"]),
])
def test_injector_outside_says_which_end_and_bound(capsys, tmp_path, sets, words):
    line = run_plate(capsys, tmp_path, *sets)
    for w in ["injection.position/width", *words]:
        assert w in line, line


@pytest.mark.parametrize(("setting", "words"), [
    ("walls.5.name=x", ["--set walls.5.name", "'5' must index the 1 entries"]),
    ("walls.x.name=x", ["--set walls.x.name", "'x' must index"]),
    ("=3", ["--set", "'=3'", "dotted key"]),
    ("injection..parcels=3", ["--set", "dotted key"]),
])
def test_set_with_a_bad_key_path(capsys, tmp_path, setting, words):
    line = run_plate(capsys, tmp_path, setting)
    for w in words:
        assert w in line, line


def test_set_appends_a_wall(tmp_path):
    cfg, _ = load_run_config(PLATE, ['walls.1={type="polyline", name="b", '
                                     'points=[[0.0, 0.0], [1e-4, 0.0]]}'])
    assert [w.name for w in cfg.walls] == ["plate", "b"]


def test_an_injector_inside_a_closed_wall_is_refused(capsys, tmp_path):
    """Parcels starting inside a closed wall would fly through it unseen (a closed wall is
    seen from outside only): refused before the run, naming injection.position, for a case
    file (the CLI, one line) and a CaseConfig made in code alike."""
    inside = (BOX_AROUND_INJECTOR, "injection.position=[-1.2e-3, 0.2e-3]")
    line = one_line_error(capsys, ["run", PLATE, *QUIET, "--out", str(tmp_path / "o"),
                                   *(a for s in inside for a in ("--set", s))])
    assert "error: injection.position" in line and "inside a closed wall" in line, line
    assert "8 of 8 parcels" in line, line
    assert not (tmp_path / "o" / "run.h5").exists()
    from particle_erosion.config import load_run_config
    from particle_erosion.engine.build import build_run

    cfg, _ = load_run_config(PLATE, list(inside))
    with pytest.raises(InputError) as err:
        build_run(cfg)
    assert err.value.field == "injection.position"
    assert build_run(load_run_config(PLATE, [])[0]).plan.position.shape[0] == 8
