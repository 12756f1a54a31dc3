"""Coupled runs on several ranks (issue 18 item 5): the fluid on N ranks and the solid on M
ranks, each chosen in the case file, against the serial run of the same case.

The flap (cases/perpendicular_flap/case.toml, 5 windows) with the fluid on 2 ranks must give
the serial tip history to 1e-8 relative. The bound, from the method: a decomposition changes
(i) the order of the sums in every reduction (round-off, ~1e-16 relative per operation) and
(ii) the preconditioner, DIC / DILU being applied per subdomain, so the linear iterates differ
and only the converged solutions agree, to the solver tolerance. With the motion's diffusivity
uniform (a distance-weighted one inflates OpenFOAM's residual normalisation so that PCG stops
after one sweep at any tolerance, docs/decisions.md: serial and parallel then differ by the
unconverged ~13 % of the motion), every solve converged to an absolute 1e-14 and the coupling
to a relative 1e-10 per window, both runs are within ~1e-10 of the same discrete fixed point:
1e-8 leaves a factor 100 for the growth over 5 windows. Measured: 6e-15 (docs/results/parallel.md;
without the uniform diffusivity or the tight tolerances, cases/perpendicular_flap/bench_ranks.py).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cases import bench_tools
from cases.perpendicular_flap import bench_ranks
from coupler.participant import ParticipantError, Window
from coupler.schema import ConfigError
from fluid_openfoam.participant import ADAPTER_LIB

ROOT = Path(__file__).resolve().parent.parent
FLAP = ROOT / "cases" / "perpendicular_flap" / "case.toml"
WINDOWS = bench_ranks.WINDOWS


def run_flap(out: Path, fluid_ranks: int = 1, solid_ranks: int = 1) -> tuple[np.ndarray, list[int]]:
    """The tip's (x, y) displacement per window and the iterations per window, with a uniform
    motion diffusivity, every linear solve to 1e-14 absolute and the coupling to 1e-10
    relative, so that a decomposition cannot change the answer beyond round-off (module
    docstring; cases/perpendicular_flap/bench_ranks.py)."""
    tip, iterations, _ = bench_ranks.run(out, bench_ranks.overrides(fluid_ranks, solid_ranks))
    return tip, iterations


@pytest.fixture(scope="module")
def serial_flap(tmp_path_factory):
    return run_flap(tmp_path_factory.mktemp("flap") / "serial")


relative = bench_ranks.relative


@pytest.mark.openfoam
@pytest.mark.dolfinx
@pytest.mark.slow
def test_flap_fluid_on_two_ranks_gives_the_serial_tip_history(serial_flap, tmp_path):
    if not ADAPTER_LIB.exists():
        pytest.skip("adapter not built (make setup)")
    tip1, it1 = serial_flap
    out = tmp_path / "fluid2"
    tip2, it2 = run_flap(out, fluid_ranks=2)
    assert sorted(p.name for p in (out / "fluid").glob("processor*")) == ["processor0", "processor1"]
    assert "nProcs : 2" in (out / "fluid" / "log.pimpleFoam").read_text()
    assert len(tip1) == len(tip2) == WINDOWS
    assert np.abs(tip1).max() > 1e-3                  # the flap moved: the comparison means something
    assert it2 == it1
    assert relative(tip2, tip1) < 1e-8


def test_fluid_ranks_are_checked_in_the_case_file():
    for bad, said in ((0, "must be >= 1"), (1.5, "must be"), ("2", "must be"), (True, "must be")):
        with pytest.raises(ConfigError, match=r"participants\.fluid\.n_procs: " + said):
            bench_tools.scene(FLAP, "build/runs/unused", {"participants": {"fluid": {"n_procs": bad}}})


@pytest.mark.openfoam
@pytest.mark.dolfinx
@pytest.mark.slow
@pytest.mark.parametrize("fluid_ranks, solid_ranks", [(1, 2), (2, 2)])
def test_flap_solid_on_two_ranks_gives_the_serial_tip_history(serial_flap, tmp_path, fluid_ranks, solid_ranks):
    """The wall on its own 2 ranks (solid_fenicsx/ranks.py): the same bound as the fluid's
    (module docstring); the 2-rank LU (MUMPS) differs from the serial one by round-off
    (measured 1.2e-13 relative)."""
    if not ADAPTER_LIB.exists():
        pytest.skip("adapter not built (make setup)")
    tip1, it1 = serial_flap
    out = tmp_path / f"f{fluid_ranks}s{solid_ranks}"
    tip2, it2 = run_flap(out, fluid_ranks, solid_ranks)
    assert it2 == it1
    assert relative(tip2, tip1) < 1e-8
    assert sorted(p.name for p in (out / "restart" / "solid").iterdir()) == [f"{WINDOWS:06d}.npz"]


# -- the wall on M ranks, without a fluid -------------------------------------------------------
DT = 0.01
WALL = {"mesh": {"kind": "rectangle", "x0": [-0.05, 0.0], "x1": [0.05, 1.0], "nx": 2, "ny": 12},
        "materials": {"1": {"E": 4e6, "nu": 0.3, "rho": 3000.0}}, "wet": [1, 2, 4], "clamp": [3],
        "dt": DT, "degree": 2}


def drive(p, windows: int = 4, first: int = 1) -> list[np.ndarray]:
    """Windows ``first`` .. ``windows`` as an implicit scheme calls them: save, an iterate with
    half the load, restore, the final iterate, accept (the load: per-vertex forces varying in
    time); every second window is a write window."""
    n = next(iter(p.start().values())).size
    out = []
    for k in range(first, windows + 1):
        w = Window(k, (k - 1) * DT, DT, write=k % 2 == 0)
        f = np.zeros((n, 3))
        f[:, 0], f[:, 1] = 60.0 * np.sin(7.0 * w.t_end) / n, 20.0 * np.cos(3.0 * w.t_end) / n
        p.save_state()
        p.solve_begin(w, {"Force": 0.5 * f})
        p.solve_end()
        p.restore_state()
        p.solve_begin(w, {"Force": f})
        out.append(p.solve_end()["Displacement"])
        p.accept(w)
    return out


MARK = "FSI_TEST_MARK"


def rank_processes(mark: Path, within_s: float = 2.0) -> list[int]:
    """This test's wall ranks and their launcher (their environment carries
    ``FSI_TEST_MARK=<mark>``: other test runs may have ranks of their own) still alive ``within_s`` after the call (SIGKILL is
    delivered by the kernel, not at the instant kill() returns; the fluid's tests allow 2 s)."""
    t0 = time.monotonic()
    while True:
        alive = [int(p.name) for p in Path("/proc").iterdir() if p.name.isdigit() and _is_rank(p, mark)]
        if not alive or time.monotonic() - t0 > within_s:
            return alive
        time.sleep(0.05)


def _is_rank(proc: Path, mark: Path) -> bool:
    try:
        return (b"solid_fenicsx.rank_worker" in (proc / "cmdline").read_bytes()
                and f"{MARK}={mark}".encode() in (proc / "environ").read_bytes().split(b"\0"))
    except OSError:
        return False


@pytest.fixture
def marked(tmp_path, monkeypatch):
    """The ranks this test starts carry ``FSI_TEST_MARK=<tmp_path>`` in their environment."""
    monkeypatch.setenv(MARK, str(tmp_path))
    return tmp_path


@pytest.mark.dolfinx
def test_wall_on_two_ranks_gives_the_serial_displacements_and_leaves_nothing_running(marked, tmp_path):
    """The proxy runs the same wall on 2 ranks: the same interface points in the same order
    (input node order, docs/solid.md) and the serial displacements to the round-off of a
    backward-stable LU on another partition (a relative eps * cond; this 2 x 12 P2 operator,
    M / (beta dt^2) + K, is well conditioned: 1e-10 is far above it). finish() ends every rank."""
    from solid_fenicsx.participant import FenicsxWallParticipant
    from solid_fenicsx.ranks import WallOnRanks
    serial = FenicsxWallParticipant.from_config(dict(WALL))
    ranks = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    ranks.run_dir = tmp_path
    assert isinstance(ranks, WallOnRanks) and ranks.needs.separate_process
    assert ranks.reads == serial.reads and ranks.writes == serial.writes
    d1, d2 = drive(serial), drive(ranks)
    assert np.array_equal(serial.iface.points, ranks._meshes["solid_wet"].points)
    scale = max(np.abs(d).max() for d in d1)
    assert scale > 1e-6
    assert max(np.abs(a - b).max() for a, b in zip(d1, d2)) < 1e-10 * scale
    pid = ranks.proc.pid
    ranks.finish()
    assert ranks.proc.returncode == 0 and not Path(f"/proc/{pid}").exists()
    assert rank_processes(tmp_path) == []
    assert ranks._dir is None


@pytest.mark.dolfinx
def test_wall_on_two_ranks_resumes(tmp_path):
    """A resumed 2-rank wall continues from its restart file: the round trip is exact
    (docs/solid.md, Restart) and the 2-rank solve repeats to round-off (1.5e-15 of the largest
    displacement measured there between two uninterrupted 2-rank runs): 1e-12."""
    from solid_fenicsx.participant import FenicsxWallParticipant
    full = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    full.run_dir = tmp_path
    reference = drive(full, 4)
    full.finish()
    resumed = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    resumed.run_dir = tmp_path
    resumed.resume_at(2 * DT, 2)
    again = drive(resumed, 4, first=3)
    resumed.finish()
    scale = max(np.abs(d).max() for d in reference)
    assert max(np.abs(a - b).max() for a, b in zip(reference[2:], again)) < 1e-12 * scale
    missing = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    missing.run_dir = tmp_path / "elsewhere"
    with pytest.raises(ParticipantError, match="no restart file for window 2"):
        missing.resume_at(2 * DT, 2)


@pytest.mark.dolfinx
def test_a_rank_error_names_the_wall_and_kill_ends_every_rank(marked, tmp_path):
    from solid_fenicsx.participant import FenicsxWallParticipant
    ranks = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    ranks.run_dir = tmp_path
    ranks.start()
    with pytest.raises(ParticipantError, match=r"FEniCSx wall on 2 ranks\): restore_state failed on a rank: "
                                               r"rank 0: RuntimeError: solid: restore_state\(\) before save_state\(\)"):
        ranks.restore_state()
    assert rank_processes(tmp_path) == []          # the error killed the ranks
    again = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    again.run_dir = tmp_path
    again.start()
    again.kill()
    assert rank_processes(tmp_path) == []


def test_solid_ranks_are_checked_in_the_case_file():
    for bad, said in ((0, "must be >= 1"), (-2, "must be >= 1"), (2.0, "must be an integer"),
                      ("2", "must be an integer"), (True, "must be an integer")):
        with pytest.raises(ConfigError, match=r"participants\.solid\.n_procs: " + said):
            bench_tools.scene(FLAP, "build/runs/unused", {"participants": {"solid": {"n_procs": bad}}})


# -- past one machine: the TCP link listens only where the case file says -----------------------
def listeners_of_this_process() -> list[str]:
    out = subprocess.run(["ss", "-H", "-l", "-t", "-n", "-p"], capture_output=True, text=True).stdout
    return [ln.split()[3] for ln in out.splitlines() if f"pid={os.getpid()}," in ln]


def external_address() -> str | None:
    """An address of this machine other than loopback (None: the machine has none)."""
    out = subprocess.run(["hostname", "-I"], capture_output=True, text=True).stdout.split()
    v4 = [a for a in out if "." in a and not a.startswith("127.")]
    return v4[0] if v4 else None


@pytest.mark.skipif(shutil.which("ss") is None, reason="needs ss (iproute2) to list listening sockets")
@pytest.mark.parametrize("host", ["127.0.0.1", "localhost", "external"])
def test_the_tcp_link_listens_only_on_the_case_files_address(host):
    """``address = "tcp:<host>:<port>"`` binds that one address: not every interface (0.0.0.0,
    [::]), and not loopback as well when an external interface is named (allow_remote)."""
    from fluid_openfoam.protocol import Link
    if host == "external":
        host = external_address()
        if host is None:
            pytest.skip("no address but loopback on this machine")
    link = Link(f"tcp:{host}:0", allow_remote=True)
    try:
        port = link.address.rsplit(":", 1)[1]
        mine = [a for a in listeners_of_this_process() if a.rsplit(":", 1)[1] == port]
        expected = "127.0.0.1" if host == "localhost" else host
        assert mine == [f"{expected}:{port}"], mine
    finally:
        link.close()


@pytest.mark.dolfinx
@pytest.mark.skipif(shutil.which("ss") is None, reason="needs ss (iproute2) to list listening sockets")
def test_the_solid_ranks_and_their_launcher_listen_on_no_port(tmp_path):
    """mpiexec.gforker and the wall's ranks open no TCP or UDP listener (hydra's mpiexec would
    listen on 0.0.0.0, docs/solid.md); the ranks reach each other through shared memory."""
    from fluid_openfoam import launch
    from solid_fenicsx.participant import FenicsxWallParticipant
    ranks = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    ranks.run_dir = tmp_path
    ranks.start()
    try:
        pids = [ranks.proc.pid] + launch.descendants(ranks.proc.pid)
        assert len(pids) == 3                              # the launcher and its 2 ranks
        out = subprocess.run(["ss", "-H", "-l", "-t", "-u", "-n", "-p"], capture_output=True, text=True).stdout
        assert [ln for ln in out.splitlines() if any(f"pid={q}," in ln for q in pids)] == []
    finally:
        ranks.finish()


@pytest.mark.dolfinx
def test_an_abort_during_a_solve_ends_every_rank(marked, tmp_path):
    """abort() between solve_begin and solve_end (a parallel scheme whose other participant
    failed): the pending reply is read, the ranks stop and exit 0."""
    from solid_fenicsx.participant import FenicsxWallParticipant
    ranks = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    ranks.run_dir = tmp_path
    n = next(iter(ranks.start().values())).size
    ranks.save_state()
    ranks.solve_begin(Window(1, 0.0, DT), {"Force": np.ones((n, 3)) / n})
    ranks.abort("the fluid failed")
    assert ranks.proc.returncode == 0
    assert rank_processes(tmp_path) == []


def test_a_missing_launcher_is_named(tmp_path, monkeypatch):
    from solid_fenicsx.participant import FenicsxWallParticipant
    monkeypatch.setenv("FSI_SOLID_MPIEXEC", str(tmp_path / "no-mpiexec"))
    ranks = FenicsxWallParticipant.from_config(dict(WALL, n_procs=2))
    ranks.run_dir = tmp_path
    with pytest.raises(ParticipantError, match=r"n_procs = 2 needs the MPI launcher .*no-mpiexec"):
        ranks.start()


@pytest.mark.openfoam
@pytest.mark.dolfinx
@pytest.mark.slow
@pytest.mark.parametrize("sig, delay", [(signal.SIGINT, 1.0), (signal.SIGKILL, 0.0), (signal.SIGKILL, 1.0)])
def test_no_rank_outlives_the_coupler(marked, tmp_path, sig, delay):
    """`python -m coupler run` on the flap with the solid on 2 ranks, signalled ``delay`` s after
    the ranks appear (0: while they still import MPI): SIGINT stops the run (participants
    aborted, rc 130); SIGKILL runs no code of the coupler (the launcher's PR_SET_PDEATHSIG, then
    each rank's, or a rank's check that the coupler is alive); no rank is left either way."""
    if not ADAPTER_LIB.exists():
        pytest.skip("adapter not built (make setup)")
    text = FLAP.read_text()
    for old, new in (('output_dir = "build/runs/perpendicular_flap"', f'output_dir = "{tmp_path}/out"'),
                     ('work_dir = "build/runs/perpendicular_flap/fluid"', f'work_dir = "{tmp_path}/out/fluid"'),
                     ('type = "fenicsx-wall"', 'type = "fenicsx-wall"\nn_procs = 2')):
        assert old in text
        text = text.replace(old, new)
    case = tmp_path / "case.toml"
    case.write_text(text)
    coupler = subprocess.Popen([sys.executable, "-m", "coupler", "run", str(case), "--quiet"], cwd=ROOT,
                               env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.monotonic()
    while len(rank_processes(tmp_path, within_s=0.0)) < 3 and time.monotonic() - t0 < 60 and coupler.poll() is None:
        time.sleep(0.05)
    assert len(rank_processes(tmp_path, within_s=0.0)) == 3      # mpiexec.gforker and its 2 ranks
    time.sleep(delay)
    coupler.send_signal(sig)
    out, _ = coupler.communicate(timeout=60)
    assert coupler.returncode == (130 if sig == signal.SIGINT else -signal.SIGKILL), out
    assert rank_processes(tmp_path) == [], out


@pytest.mark.dolfinx
def test_a_connection_without_the_run_token_is_dropped():
    """The wall's link admits only the peer whose first message is the run's token; another
    one (wrong token, or more than 4096 bytes) is closed and the wait goes on."""
    import socket
    import threading
    import types
    from multiprocessing.connection import Connection
    from solid_fenicsx.participant import FenicsxWallParticipant
    from solid_fenicsx.ranks import WallOnRanks
    ranks = WallOnRanks(FenicsxWallParticipant(config=dict(WALL)), 2)
    server = ranks._listen()
    ranks.proc = types.SimpleNamespace(poll=lambda: None)      # a launcher that runs
    path = str(ranks._dir / "solid.sock")

    def peer(first: bytes) -> Connection:
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.connect(path)
        c = Connection(s.detach())
        c.send_bytes(first)
        return c
    got = []
    waiter = threading.Thread(target=lambda: got.append(ranks._accept(server, "secret")))
    waiter.start()
    try:
        wrong, big, right = peer(b"0" * 32), peer(b"x" * 5000), peer(b"secret")
        waiter.join(timeout=30)
        conn, = got
        conn.send(("hello", ()))
        assert right.recv() == ("hello", ())
        for dropped in (wrong, big):
            with pytest.raises((EOFError, ConnectionResetError)):   # closed (reset: data unread)
                dropped.recv_bytes()
    finally:
        server.close()
        ranks._close()
