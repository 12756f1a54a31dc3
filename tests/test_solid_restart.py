"""Restart of the FEniCSx wall (issue 17 item 1): a wall driven by a fixed load history for 2N
windows against one stopped after window N (its restart file written at that write window),
rebuilt from the same table, resumed at N and run to 2N.

Serially the resumed windows are bit-identical (exact equality asserted): the restart file
holds the accepted state d_n, v_n, a_n and the loads of the accepted window exactly (float64
copies, no arithmetic), the rebuilt wall assembles the same matrices, its LU solver gets the
same matrix, and every window then computes from the same numbers. On 2 ranks the round trip
through the file is exact, the continuation within the solver's own run-to-run round-off (see
the 2-rank test)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dolfinx_solver")

pytestmark = pytest.mark.dolfinx

from coupler.cli import main  # noqa: E402
from coupler.history import read  # noqa: E402
from coupler.participant import ParticipantError, Window  # noqa: E402
from coupler.resume import read_tree  # noqa: E402
from solid_fenicsx.participant import FenicsxWallParticipant  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DT, N = 0.01, 6
FLAP = {"mesh": {"kind": "rectangle", "x0": [-0.05, 0.0], "x1": [0.05, 1.0], "nx": 2, "ny": 12},
        "materials": {"1": {"E": 4e6, "nu": 0.3, "rho": 3000.0}}, "wet": [1, 2, 4], "clamp": [3],
        "dt": DT, "degree": 2}
WALLS = {
    "linear-newmark-p2": FLAP,                                      # forces spread as P1 tractions
    "svk-newmark-p2": dict(FLAP, model="svk"),                      # Newton, warm start
    "linear-alpha-p1": dict(FLAP, degree=1, time={"scheme": "generalized_alpha", "rho_inf": 0.5}),  # nodal forces
    "neohookean-alpha-traction": dict(FLAP, model="neohookean", load="traction",
                                      time={"scheme": "generalized_alpha", "rho_inf": 0.8}),
}


def loads(wall, window, n):
    """The fixed load history: per-vertex values at the window's end time."""
    t = window.t_end
    f = np.zeros((n, 3))
    f[:, 0], f[:, 1] = 60.0 * np.sin(7.0 * t) / n, 20.0 * np.cos(3.0 * t) / n
    if wall.load == "traction":
        return {"Traction": 1e3 * f}
    return {"Force": f}


def t_end(k: int) -> float:
    return Window(k, (k - 1) * DT, DT).t_end


def wall(table, run_dir):
    p = FenicsxWallParticipant.from_config(dict(table))
    p.run_dir = run_dir
    return p


def run(p, windows) -> list:
    """Windows as an implicit scheme calls them: save, a first iterate with another load,
    restore, the final iterate, accept; every third window is a write window."""
    n = p.iface.size
    out = []
    for k in windows:
        w = Window(k, (k - 1) * DT, DT, write=k % 3 == 0)
        p.save_state()
        p.solve(w, {name: 0.5 * v for name, v in loads(p, w, n).items()})
        p.restore_state()
        out.append(p.solve(w, loads(p, w, n))[p._write])
        p.accept(w)
    return out


def state(p) -> dict:
    return {k: np.asarray(v) for k, v in p.solver.get_state().items()}


def same(a: dict, b: dict) -> bool:
    return all(np.array_equal(a[k], b[k]) for k in a)


def uninterrupted_and_resumed(table, tmp: Path):
    full = wall(table, tmp / "full")
    full.start()
    reference = run(full, range(1, 2 * N + 1))
    stopped = wall(table, tmp / "stopped")
    stopped.start()
    run(stopped, range(1, N + 1))
    resumed = wall(table, tmp / "stopped")
    resumed.resume_at(t_end(N), N)
    resumed.start()
    loaded = same(state(stopped), state(resumed))          # the round trip through the file
    return full, reference, resumed, run(resumed, range(N + 1, 2 * N + 1)), loaded


@pytest.mark.parametrize("name", sorted(WALLS))
def test_resumed_wall_is_bit_identical(name, tmp_path):
    full, reference, resumed, again, loaded = uninterrupted_and_resumed(WALLS[name], tmp_path)
    assert loaded
    assert np.abs(reference[N - 1]).max() > 1e-6               # the state at the stop is not trivial
    for k, (a, b) in enumerate(zip(reference[N:], again), N + 1):
        assert np.array_equal(a, b), f"window {k}"
    assert same(state(full), state(resumed))
    # the restart file matters: the same windows from rest differ
    fresh = wall(WALLS[name], None)
    fresh.start()
    assert not np.array_equal(run(fresh, range(N + 1, N + 2))[0], reference[N])


def test_restart_files_complete_and_named(tmp_path):
    p = wall(FLAP, tmp_path)
    p.start()
    run(p, range(1, N + 1))
    folder = tmp_path / "restart" / "solid"
    assert sorted(f.name for f in folder.iterdir()) == ["000003.npz", "000006.npz"]   # no temporary left
    with np.load(folder / "000006.npz") as z:
        meta = json.loads(str(z["__meta__"]))
    assert meta["index"] == N and meta["t"] == t_end(N) and meta["model"] == "linear" and meta["ranks"] == 1


def test_resumed_output_goes_next_to_the_earlier_one(tmp_path):
    """VTX files cannot be appended to: the resumed run writes its own beside the first run's."""
    table = dict(FLAP, output={"dir": str(tmp_path / "vtx"), "stress": False})
    first = wall(table, tmp_path)
    first.start()
    run(first, range(1, N + 1))
    first.finish()
    again = wall(table, tmp_path)
    again.resume_at(t_end(N), N)
    again.start()
    run(again, range(N + 1, N + 4))
    again.finish()
    assert (tmp_path / "vtx" / "displacement.bp").is_dir()
    assert (tmp_path / "vtx" / f"resumed_at_{N:06d}" / "displacement.bp").is_dir()


def test_resume_errors_name_the_file(tmp_path):
    with pytest.raises(ParticipantError, match="cannot resume without a run directory"):
        wall(FLAP, None).resume_at(t_end(N), N)
    with pytest.raises(ParticipantError, match=r"no restart file for window 5: .*000005.npz"):
        wall(FLAP, tmp_path).resume_at(t_end(5), 5)
    p = wall(FLAP, tmp_path)
    p.start()
    run(p, range(1, N + 1))
    late = wall(FLAP, tmp_path)
    late.resume_at(t_end(N) + DT / 2, N)
    with pytest.raises(ParticipantError, match=r"000006.npz: window 6 at t = 0\.06\d*, not window 6 at t = 0\.065"):
        late.start()
    other = wall(dict(FLAP, model="svk"), tmp_path)
    other.resume_at(t_end(N), N)
    with pytest.raises(ParticipantError, match="written by a wall with model = 'linear', this one has 'svk'"):
        other.start()
    finer = wall(dict(FLAP, mesh=dict(FLAP["mesh"], ny=14)), tmp_path)
    finer.resume_at(t_end(N), N)
    with pytest.raises(ParticipantError, match="nodes of V, the mesh has"):
        finer.start()


def test_a_write_failure_names_the_file_and_window(tmp_path):
    (tmp_path / "restart").write_text("not a folder")
    p = wall(FLAP, tmp_path)
    p.start()
    with pytest.raises(ParticipantError, match=r"cannot write its restart file .*000003.npz \(window 3\)"):
        run(p, range(1, 4))


SCRIPT = """
import json, sys
from pathlib import Path
sys.path.insert(0, {tests!r})
import numpy as np
import test_solid_restart as t
from solid_fenicsx.mpi import MPI

tmp = Path(sys.argv[1])
out = {{}}
full, reference, resumed, again, loaded = t.uninterrupted_and_resumed(t.FLAP, tmp / "two")
out["loaded_exactly"] = bool(MPI.COMM_WORLD.allreduce(int(loaded), op=MPI.MIN))
out["max_d"] = max(float(np.abs(a).max()) for a in reference)
out["max_diff"] = max(float(np.abs(a - b).max()) for a, b in zip(reference[t.N:], again))
serial = t.wall(t.FLAP, tmp / "serial")          # the restart file a serial run wrote
serial.resume_at(t.t_end(t.N), t.N)
serial.start()
out["loaded"] = {{k: serial.iface.gather(getattr(serial.solver, k)).tolist() for k in ("u_n", "v_n", "a_n")}}
if MPI.COMM_WORLD.rank == 0:
    print("RESULT" + json.dumps(out))
"""


def test_two_ranks_resume_and_read_a_serial_restart(tmp_path):
    """On 2 ranks: the state loaded from the file equals the state written, exactly, on every
    rank; a restart file written by a serial run loads on 2 ranks to the same interface state
    (nodes matched by coordinates, values copied, exactly). The resumed windows equal the
    uninterrupted ones within 1e-12 max |d|, not exactly: the 2-rank solve itself is not
    bit-reproducible on a loaded machine (most likely MUMPS's dynamic scheduling of its parallel
    factorisation, which follows the order in which messages arrive): two uninterrupted 2-rank runs of these windows were measured
    to differ by up to 6.5e-19 m, 1.5e-15 of max |d| (serial runs did not differ in 12
    repetitions under the same load). The bound is 1000 times that."""
    serial = wall(FLAP, tmp_path / "serial")
    serial.start()
    run(serial, range(1, N + 1))
    expected = {k: serial.iface.gather(getattr(serial.solver, k)) for k in ("u_n", "v_n", "a_n")}
    script = tmp_path / "resume_two.py"
    script.write_text(SCRIPT.format(tests=str(ROOT / "tests")))
    venv = ROOT / ".venv" / "bin"
    r = subprocess.run([str(venv / "mpiexec"), "-n", "2", str(venv / "python"), str(script), str(tmp_path)],
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                       timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads([ln for ln in r.stdout.splitlines() if ln.startswith("RESULT")][0][len("RESULT"):])
    assert out["loaded_exactly"]
    assert out["max_diff"] <= 1e-12 * out["max_d"], out
    for k, v in expected.items():
        assert np.array_equal(np.array(out["loaded"][k]), v), k


CASE = """
[run]
end_time = 0.12
dt = 0.01
write_interval = 3
[coupling]
scheme = "serial-implicit"
participants = ["fluid", "solid"]
max_iterations = 30
on_max_iterations = "error"
predictor = "linear"
[[coupling.convergence]]
type = "relative"
data = "displacement"
limit = 1e-8
[coupling.acceleration]
type = "iqn-ils"
initial_relaxation = 0.1
reuse = 4
[participants.fluid]
type = "coupler.reference.synthetic:SyntheticFluid"
points = [[-0.05, 0.2, 0], [-0.05, 0.5, 0], [-0.05, 0.8, 0], [0.05, 0.2, 0], [0.05, 0.5, 0], [0.05, 0.8, 0], [0, 1, 0]]
areas = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.1]
f0 = 2.0
added_mass = 2000.0
[participants.solid]
type = "fenicsx-wall"
wet = [1, 2, 4]
clamp = [3]
read_data = "force"
write_data = "displacement"
mesh = { kind = "rectangle", x0 = [-0.05, 0.0], x1 = [0.05, 1.0], nx = 2, ny = 12 }
materials = { 1 = { E = 4e6, nu = 0.3, rho = 3000 } }
[[data]]
name = "force"
from = "fluid"
to = "solid"
mapping = { type = "nearest-neighbour" }
constraint = "conservative"
[[data]]
name = "displacement"
from = "solid"
to = "fluid"
mapping = { type = "nearest-neighbour" }
constraint = "consistent"
"""


def test_coupled_run_resumed_with_the_cli_equals_the_uninterrupted_one(tmp_path):
    """``python -m coupler run --windows 6`` then ``--resume`` to 12 windows, the wall against
    an added-mass fluid (IQN-ILS reusing 4 windows): every window's and iteration's residual,
    the iteration counts and the wall's final restart file equal the uninterrupted run's."""
    case = tmp_path / "case.toml"
    case.write_text(CASE)
    assert main(["run", str(case), "--output", str(tmp_path / "ref"), "--quiet"]) == 0
    assert main(["run", str(case), "--output", str(tmp_path / "cut"), "--quiet", "--windows", "6"]) == 0
    assert main(["run", str(case), "--output", str(tmp_path / "cut"), "--quiet", "--resume"]) == 0
    a, b = read(tmp_path / "ref" / "history.h5"), read(tmp_path / "cut" / "history.h5")
    assert list(b["windows"]["index"]) == list(range(1, 13))
    for group in ("windows", "iterations"):
        for name in ("displacement", "force"):
            np.testing.assert_array_equal(a[group]["residual"][name], b[group]["residual"][name])
    assert list(a["windows"]["iterations"]) == list(b["windows"]["iterations"])
    ra, rb = (read_tree(tmp_path / d / "restart" / "solid" / "000012.npz") for d in ("ref", "cut"))
    for key in ("u_n", "v_n", "a_n", "f_old"):
        np.testing.assert_array_equal(ra["V"][key], rb["V"][key])
    np.testing.assert_array_equal(ra["Vt"]["t_old"], rb["Vt"]["t_old"])
