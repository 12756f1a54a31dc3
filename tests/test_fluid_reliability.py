"""The OpenFOAM participant when things go wrong (issue 17): a private, token-checked link; TCP
only on purpose; timeouts; no solver left running whatever ends the coupler; a dead solver
named with its exit and log; time folders complete or absent and a resume from the last
complete one; the table checked before anything is generated or removed.

The first half needs no OpenFOAM (sockets, processes, files); the second runs pimpleFoam on
the flap's fluid case, one solver at a time."""

from __future__ import annotations

import os
import re
import signal
import socket
import stat
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from cases import bench_tools, runner
from cases.checks.fluid import bend
from cases.perpendicular_flap.fluid_case import flap_fluid_case, write_flap_fluid
from coupler.observers import Observer
from coupler.participant import ParticipantError, Window
from coupler.schema import ConfigError
from coupler.schemes.base import CouplingError
from fluid_openfoam import case_checks, commands, config, launch, restart
from fluid_openfoam.case_setup import foam_env, set_link
from fluid_openfoam.foam_fields import max_abs_diff
from fluid_openfoam.participant import ADAPTER_LIB, OpenFOAMParticipant
from fluid_openfoam.protocol import UNIX_PATH_MAX, Link, LinkClosed, LinkTimeout, check_address

ROOT = Path(__file__).resolve().parent.parent


def connect_unix(link: Link, first: str | None) -> socket.socket:
    """A peer on ``link``'s Unix socket that sends ``first`` as its first text frame."""
    c = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    c.connect(link.address[5:])
    if first is not None:
        data = first.encode()
        c.sendall(struct.pack("<IIQ", 3, 1, len(data)) + data)
    return c


# -- the link ---------------------------------------------------------------------------------
def test_private_socket_directory_and_file_modes():
    link = Link()
    path = Path(link.address[5:])
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert len(os.fsencode(str(path))) < 64          # short whatever the case's location
    link.close()
    assert not path.exists() and not path.parent.exists()


def test_the_socket_folder_of_a_dead_coupler_is_removed_by_the_next():
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = Path(f"/tmp/fsi-{dead.pid}-abcd")
    stale.mkdir(mode=0o700)
    (stale / "fluid.sock").touch()
    mine = Path(f"/tmp/fsi-{os.getpid()}-efgh")
    mine.mkdir(mode=0o700)
    Link().close()
    assert not stale.exists() and mine.exists()
    mine.rmdir()


def test_a_connection_without_the_token_is_dropped_and_the_wait_goes_on():
    link = Link(timeout=5)
    peers = []

    def peers_connect():
        peers.append(connect_unix(link, f"{commands.CONNECT} version=3 token=wrong"))
        peers.append(connect_unix(link, "HELLO version=2 nProcs=1"))      # a stale adapter
        peers.append(connect_unix(link, f"{commands.CONNECT} version=3 token={link.token}"))

    t = threading.Thread(target=peers_connect)
    t.start()
    kv = link.accept(timeout=10)
    t.join()
    assert kv["token"] == link.token and len(link.dropped) == 2
    assert "wrong token" in link.dropped[0]
    assert "protocol version 2" in link.dropped[1] and "make setup" in link.dropped[1]
    for c in peers:
        c.close()
    link.close()


@pytest.mark.parametrize("address, remote, why", [
    ("tcp:0.0.0.0:5000", False, "not a loopback address"),
    ("tcp::5000", False, "must name an interface"),
    ("tcp:127.0.0.1:99999", False, "port"),
    ("unix:/" + "x" * UNIX_PATH_MAX, False, "at most 107"),
    ("udp:127.0.0.1:1", False, "give unix:/path or tcp:host:port"),
])
def test_addresses_that_are_refused(address, remote, why):
    assert why in check_address(address, remote)


def test_loopback_and_meant_remote_tcp_are_accepted():
    assert check_address("tcp:127.0.0.1:0") == "" and check_address("tcp:localhost:5000") == ""
    assert check_address("tcp:0.0.0.0:5000", allow_remote=True) == ""


def test_tcp_link_admits_its_token_only():
    link = Link("tcp:127.0.0.1:0")
    host, port = link.address[4:].rsplit(":", 1)

    def peer():
        c = socket.create_connection((host, int(port)))
        data = f"{commands.CONNECT} version=3 token={link.token}".encode()
        c.sendall(struct.pack("<IIQ", 3, 1, len(data)) + data)
        time.sleep(0.2)
        c.close()

    t = threading.Thread(target=peer)
    t.start()
    assert link.accept(timeout=5)["version"] == "3"
    t.join()
    link.close()


def test_a_reset_connection_is_link_closed_not_a_raw_socket_error():
    link = Link("tcp:127.0.0.1:0")
    host, port = link.address[4:].rsplit(":", 1)
    c = socket.create_connection((host, int(port)))
    data = f"{commands.CONNECT} version=3 token={link.token}".encode()
    c.sendall(struct.pack("<IIQ", 3, 1, len(data)) + data)
    link.accept(timeout=5)
    link.send_text("SAVE")                 # unread by the peer: its close sends a reset
    c.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    c.close()
    with pytest.raises(LinkClosed):
        link.recv_text()
    with pytest.raises(LinkClosed):
        for _ in range(100):
            link.send_text("SAVE")
    link.close()


def test_a_broken_link_is_an_error_even_with_sigpipe_at_its_default():
    """gmsh.initialize() (mesh generators run it in the coupler's process) sets SIGPIPE back to
    its default action, terminate: a send to a solver that went away must still be LinkClosed
    (MSG_NOSIGNAL), not a coupler killed by SIGPIPE. In a subprocess, so a regression cannot
    take the test session down."""
    script = ("import signal, sys; signal.signal(signal.SIGPIPE, signal.SIG_DFL); "
              f"sys.path.insert(0, {str(Path(__file__).parent)!r}); "
              "import test_fluid_reliability as t; "
              "t.test_a_reset_connection_is_link_closed_not_a_raw_socket_error(); print('survived')")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60,
                         cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 0 and "survived" in out.stdout, (out.returncode, out.stderr[-2000:])


def test_a_silent_peer_is_a_timeout():
    link = Link(timeout=0.3)
    c = connect_unix(link, f"{commands.CONNECT} version=3 token={link.token}")
    link.accept(timeout=5)
    t0 = time.monotonic()
    with pytest.raises(LinkTimeout):
        link.recv_text()
    # not before its limit; the upper bound only tells a timeout from a hang (a loaded machine may be slow)
    assert 0.3 <= time.monotonic() - t0 < 30.0
    c.close()
    link.close()


# -- processes --------------------------------------------------------------------------------
def gone(pids: list[int], within: float = 5.0) -> bool:
    """Every process of ``pids`` ends within ``within`` s (SIGKILL is delivered asynchronously)."""
    t0 = time.monotonic()
    while any(alive(p) for p in pids) and time.monotonic() - t0 < within:
        time.sleep(0.02)
    return not any(alive(p) for p in pids)


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead for our purpose
    stat_line = Path(f"/proc/{pid}/stat").read_text() if Path(f"/proc/{pid}/stat").exists() else ""
    return bool(stat_line) and stat_line.split(")")[-1].split()[0] != "Z"


def test_kill_ends_the_process_group_and_describes_it(tmp_path):
    p = launch.spawn(["sh", "-c", "sleep 60 & sleep 60"], tmp_path / "log", tmp_path, dict(os.environ))
    time.sleep(0.2)
    children = [int(x) for x in subprocess.run(["pgrep", "-g", str(p.pid)], capture_output=True,
                                               text=True).stdout.split()]
    launch.kill(p)
    assert launch.describe_exit(p.returncode) == "killed by signal SIGKILL"
    assert children and gone(children, within=1.0)


def test_a_sigkilled_parent_takes_its_solver_down(tmp_path):
    """PR_SET_PDEATHSIG: the kernel ends the child when the coupler dies without running code."""
    script = ("import os, sys, time; from pathlib import Path; from fluid_openfoam import launch\n"
              f"p = launch.spawn(['sleep', '60'], Path('{tmp_path}/log'), Path('{tmp_path}'), dict(os.environ))\n"
              "print(p.pid, flush=True); time.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                              env={**os.environ, "PYTHONPATH": str(ROOT)})
    child = int(parent.stdout.readline())
    assert alive(child)
    parent.kill()
    parent.wait()
    assert gone([child], within=1.0)


def test_exit_descriptions():
    assert launch.describe_exit(1) == "exit code 1"
    assert launch.describe_exit(-signal.SIGTERM) == "killed by signal SIGTERM"
    assert launch.describe_exit(None) == "still running"


# -- time folders and resume ------------------------------------------------------------------
def fake_case(d: Path, folders: dict[str, bool], n_procs: int = 1) -> Path:
    """A case with a controlDict and time folders (name -> complete)."""
    (d / "system").mkdir(parents=True)
    (d / "system" / "controlDict").write_text("startFrom       startTime;\nstartTime       0;\ndeltaT          0.01;\n"
                                              "functions\n{\n    startTime 3;\n}\n")
    for r in restart.roots(d, n_procs):
        for i, (name, complete) in enumerate(folders.items()):
            (r / name / "uniform").mkdir(parents=True)
            (r / name / "uniform" / "time").write_text(f"index           {round(float(name) / 0.01)};\n")
            if complete:
                (r / name / restart.MARKER).write_text("time\n")
    return d


@pytest.mark.parametrize("n_procs", [1, 2])
def test_resume_from_the_complete_folder_removes_later_and_incomplete_ones(tmp_path, n_procs):
    d = fake_case(tmp_path / "c", {"0": True, "0.1": True, "0.15": False, "0.2": True, "0.3": False}, n_procs)
    assert restart.prepare_resume(d, n_procs, 0.2 - 1e-15, 20) == "0.2"
    for r in restart.roots(d, n_procs):
        assert sorted(restart.time_names(r), key=float) == ["0", "0.1", "0.2"]
    text = (d / "system" / "controlDict").read_text()
    assert "startTime       0.2;" in text and "    startTime 3;" in text    # top level only


def test_resume_names_what_is_on_disk(tmp_path):
    d = fake_case(tmp_path / "c", {"0": True, "0.1": True, "0.2": False})
    with pytest.raises(ValueError, match=r"complete: 0, 0.1; incomplete \(no .fsi-complete\): 0.2"):
        restart.prepare_resume(d, 1, 0.2, 20)
    with pytest.raises(ValueError, match="holds step 10, the coupler resumes after window 11"):
        restart.prepare_resume(d, 1, 0.1, 11)


def test_a_folder_missing_its_marker_on_one_rank_is_incomplete(tmp_path):
    d = fake_case(tmp_path / "c", {"0": True, "0.1": True}, n_procs=2)
    (d / "processor1" / "0.1" / restart.MARKER).unlink()
    assert restart.survey(d, 2) == ({"0": 0.0}, ["0.1"])


# -- checks before anything is touched ----------------------------------------------------------
FLAP = {"work_dir": "build/runs/x/fluid", "generator": "cases.perpendicular_flap.fluid_case:generate",
        "dt": 0.01}


def check(**table) -> dict:
    return config.validate({**FLAP, **table}, "case.toml", "participants.fluid")


@pytest.mark.parametrize("params, key, msg", [
    ({"levle": 1}, "levle", "not a parameter of generator"),
    ({"level": "1"}, "level", "'1' is a str"),
    ({"ddt": 2}, "ddt", "is a int"),
    ({"dt": 0.02}, "dt", "set by the participant: give it as [run] dt"),
])
def test_generator_parameters_are_checked_against_its_signature(params, key, msg):
    with pytest.raises(ConfigError, match=rf"participants\.fluid\.generator_params\.{key}: .*{re.escape(msg)}"):
        check(generator_params=params)


def test_fluid_case_fields_pass_through_a_generator_with_kw():
    assert check(generator_params={"level": 1, "write_format": "binary", "gamg_cache": True})


def test_remote_tcp_needs_allow_remote():
    with pytest.raises(ConfigError, match="participants.fluid.address: .*allow_remote = true"):
        check(address="tcp:0.0.0.0:5000")
    assert check(address="tcp:0.0.0.0:5000", allow_remote=True)


def test_a_long_socket_path_is_refused():
    with pytest.raises(ConfigError, match="at most 107"):
        check(address="unix:/tmp/" + "d" * 120 + "/s.sock")


def test_an_unwritable_work_dir_is_refused():
    with pytest.raises(ConfigError, match="participants.fluid.work_dir: .*cannot be written"):
        check(work_dir="/proc/fsi/fluid")


def test_coupled_patches_are_checked_against_an_existing_mesh(tmp_path):
    d = tmp_path / "case"
    (d / "system").mkdir(parents=True)
    (d / "constant" / "polyMesh").mkdir(parents=True)
    (d / "constant" / "polyMesh" / "boundary").write_text(
        "FoamFile\n{\n    class polyBoundaryMesh;\n}\n// two patches\n2\n(\n    flap\n    {\n        type wall;\n"
        "        inGroups 1(wall);\n    }\n    inlet\n    {\n        type patch;\n    }\n)\n")
    (d / "system" / "controlDict").write_text(
        "functions\n{\n    forces\n    {\n        patches (nothing);\n    }\n    fsiCoupler\n    {\n"
        "        type            fsiSocketCoupler;\n        patches         (flap flapp);\n"
        "        monitorPatches  (inlet);\n    }\n}\n")
    table = {"work_dir": str(d), "dt": 0.01}
    with pytest.raises(ConfigError, match=r"fsiSocketCoupler patches \['flapp'\] are not patches of the mesh"):
        config.validate(table, "case.toml", "participants.fluid")
    assert case_checks.boundary_names(d / "constant" / "polyMesh" / "boundary") == ["flap", "inlet"]



# -- pimpleFoam (one at a time; the flap's fluid case) -----------------------------------------
needs_adapter = pytest.mark.skipif(not ADAPTER_LIB.exists(), reason="adapter not built: run make setup")
DT = 0.01


def flap_case(d: Path, **kw) -> Path:
    return write_flap_fluid(flap_fluid_case(dt=DT, end_time=1.0, **kw), d)


def solver_pids(case_dir: Path) -> list[int]:
    out = subprocess.run(["pgrep", "-f", "--", f"-case {case_dir}"], capture_output=True, text=True).stdout
    return [int(x) for x in out.split() if alive(int(x))]


def drive(p: OpenFOAMParticipant, first: int, last: int, write_every: int, x0: np.ndarray) -> np.ndarray:
    """Windows ``first``..``last`` with the check's known flap motion; the total force of each."""
    forces = []
    for n in range(first, last + 1):
        w = Window(n, (n - 1) * DT, DT, write=n % write_every == 0)
        p.save_state()
        p.solve_begin(w, {"Displacement": bend(x0, n * DT)})
        forces.append(p.solve_end()["Force"].sum(axis=0))
        p.accept(w)
    return np.array(forces)


@needs_adapter
def test_a_solver_that_cannot_connect_exits(tmp_path):
    """No uncoupled run: the adapter's failed connect is fatal (not the function-object list's
    warning), within connectTimeout."""
    d = flap_case(tmp_path / "c")
    set_link(d, address=f'"unix:{tmp_path}/nobody.sock"', connectTimeout="1")
    t0 = time.monotonic()
    r = subprocess.run(["pimpleFoam", "-case", str(d)], capture_output=True, text=True, env=foam_env(), timeout=60)
    assert r.returncode != 0 and time.monotonic() - t0 < 30
    assert "no coupler listening" in r.stdout + r.stderr and "Time = 0.01" not in r.stdout


@needs_adapter
def test_an_interrupt_while_connecting_kills_the_solver(tmp_path, monkeypatch):
    d = flap_case(tmp_path / "c")
    p = OpenFOAMParticipant(d, two_d=True)

    def interrupted(self, timeout):
        t0 = time.monotonic()
        while not solver_pids(d) and time.monotonic() - t0 < 30:
            time.sleep(0.02)
        raise KeyboardInterrupt
    monkeypatch.setattr(Link, "accept", interrupted)
    with pytest.raises(KeyboardInterrupt):
        p.start()
    assert p.proc.returncode == -signal.SIGKILL and not solver_pids(d) and not Path(p.link.address[5:]).parent.exists()


@needs_adapter
@pytest.mark.parametrize("between_windows", [False, True])
def test_a_killed_solver_is_named_with_its_signal_and_log(tmp_path, between_windows):
    p = OpenFOAMParticipant(flap_case(tmp_path / "c"), two_d=True)
    x0 = p.start()["fluid-points"].points
    drive(p, 1, 2, 100, x0)
    w = Window(3, 2 * DT, DT)
    if not between_windows:
        p.solve_begin(w, {"Displacement": bend(x0, 3 * DT)})
    os.kill(p.proc.pid, signal.SIGKILL)
    with pytest.raises(ParticipantError) as exc:
        if between_windows:
            time.sleep(0.2)
            p.save_state()
        p.solve_end()
    msg = str(exc.value)
    assert msg.startswith(f"fluid (pimpleFoam in {p.case_dir})") and "[killed by signal SIGKILL]" in msg
    tail = msg.split(f"--- tail of {p.log_path} ---\n")[1]
    assert len(tail.splitlines()) >= 10


@needs_adapter
def test_a_stopped_solver_ends_a_coupled_run_after_solve_timeout(tmp_path):
    """The flap case file, 6 windows; pimpleFoam stopped (SIGSTOP) after window 2 with
    solve_timeout = 5 s: the run ends with the fluid named within 10 s."""
    stopped = {}

    class Stop(Observer):
        def __init__(self, run):
            self.fluid = run.participants["fluid"]
            self.fluid.solve_timeout = 5.0

        def window_accepted(self, scheme, window, record):
            if window.index == 2:
                os.kill(self.fluid.proc.pid, signal.SIGSTOP)
                stopped["t"] = time.monotonic()

    case = bench_tools.scene(ROOT / "cases/perpendicular_flap/case.toml", tmp_path, {"run": {"history": False}},
                             end=6 * DT)
    with pytest.raises((ParticipantError, CouplingError)) as exc:    # the scheme wraps it
        runner.run(case, observers=[Stop])
    waited = time.monotonic() - stopped["t"]
    print(f"stopped solver noticed after {waited:.2f} s")
    assert 5.0 <= waited < 10.0, waited
    assert str(exc.value).startswith("fluid (pimpleFoam") and "solve_timeout" in str(exc.value)
    assert not solver_pids(tmp_path / "fluid")


@needs_adapter
def test_resume_continues_exactly_from_the_last_complete_folder(tmp_path):
    """6 windows in one pass against 4, a kill -9, a half-written folder, and a resume from the
    folder of window 3: the same forces and the same written fields, bit for bit (PCG on p:
    GAMG repeats differ at its tolerance, docs/fluid.md). Written ascii with 17 digits, which
    round-trips doubles."""
    once = OpenFOAMParticipant(flap_case(tmp_path / "once", p_solver="PCG"), two_d=True)
    x0 = once.start()["fluid-points"].points
    ref = drive(once, 1, 6, 3, x0)
    once.finish()
    d = flap_case(tmp_path / "twice", p_solver="PCG")
    first = OpenFOAMParticipant(d, two_d=True)
    first.start()
    drive(first, 1, 4, 3, x0)
    os.kill(first.proc.pid, signal.SIGKILL)
    first.kill()
    (d / "0.05").mkdir()
    (d / "0.05" / "U").write_text("half")          # killed while writing: no marker
    second = OpenFOAMParticipant(d, two_d=True)
    second.resume_at(0.03, 3)
    meshes = second.start()       # the initial interface, not the moved mesh pimpleFoam starts on
    assert np.array_equal(meshes["fluid-points"].points, x0)
    assert not np.array_equal(second.positions(), x0)
    again = drive(second, 4, 6, 3, x0)
    second.finish()
    assert np.array_equal(again, ref[3:])
    assert not (d / "0.05").exists() and (d / "0.06" / restart.MARKER).exists()
    for f in ("U", "p", "phi", "polyMesh/points"):
        assert max_abs_diff(tmp_path / "once" / "0.06" / f, d / "0.06" / f) == 0.0, f


def flap_case_file(tmp: Path, windows: int, write_interval: int = 50, tag: str = "") -> Path:
    """The flap case file with its output (``tmp/out<tag>``, the fluid's work_dir in it) in ``tmp``."""
    text = (ROOT / "cases/perpendicular_flap/case.toml").read_text()
    for old, new in (('output_dir = "build/runs/perpendicular_flap"', f'output_dir = "{tmp}/out{tag}"'),
                     ('work_dir = "build/runs/perpendicular_flap/fluid"', f'work_dir = "{tmp}/out{tag}/fluid"'),
                     ("end_time = 5.0", f"end_time = {windows * DT}"),
                     ("write_interval = 50", f"write_interval = {write_interval}")):
        assert old in text
        text = text.replace(old, new)
    path = tmp / f"case{tag}.toml"
    path.write_text(text)
    return path


def coupler_run(case: Path, *args: str, **kw) -> subprocess.Popen:
    """``python -m coupler run case args``, SIGINT as in a terminal (a shell's background job,
    pytest's parent perhaps, ignores it, and the child would inherit that)."""
    return subprocess.Popen([sys.executable, "-m", "coupler", "run", str(case), *args], cwd=ROOT,
                            env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), **kw)


def tip_history(out: Path) -> np.ndarray:
    lines = (out / "watch_tip.csv").read_text().splitlines()[1:]
    return np.array([[float(x) for x in line.split(",")] for line in lines])


@needs_adapter
@pytest.mark.parametrize("write_interval", [10, 20])
def test_the_flap_resumed_after_20_of_40_windows_is_the_uninterrupted_run(tmp_path, write_interval):
    """The flap case file, 40 windows in one run against a run whose coupler is killed (SIGKILL)
    after window 25 and resumed from window 20 (its last write window): the tip history is the
    same, bit for bit, and so are the fluid's fields at the end. Exact because every state is
    restored exactly: the fluid's time folder (ascii, 17 digits: doubles round-trip), its initial
    interface (restart.INTERFACE), the flap's restart file, the coupler's state; and the case's
    linear solvers carry nothing from one solve to the next (with GAMG on p the resumed tip
    differs by 6e-11 m, the pressure by 1e-7: docs/fluid.md)."""
    once = coupler_run(flap_case_file(tmp_path, 40, write_interval, "_once"), "--quiet")
    assert once.wait(timeout=300) == 0, once.stdout.read()
    case = flap_case_file(tmp_path, 40, write_interval)
    first = coupler_run(case)
    for line in first.stdout:
        if re.match(r"\[\s*25/", line):
            first.kill()
            break
    first.wait()
    again = coupler_run(case, "--resume", "--quiet")
    assert again.wait(timeout=300) == 0, again.stdout.read()
    a, b = tip_history(tmp_path / "out_once"), tip_history(tmp_path / "out")
    assert a.shape == (40, 4) and np.array_equal(a, b)
    for f in ("U", "p", "phi", "polyMesh/points"):
        assert max_abs_diff(tmp_path / "out_once/fluid/0.4" / f, tmp_path / "out/fluid/0.4" / f) == 0.0, f


@needs_adapter
@pytest.mark.parametrize("sig, when", [(signal.SIGINT, 0.3), (signal.SIGINT, 1.0), (signal.SIGTERM, 1.0), (signal.SIGINT, "solver"),
                                       (signal.SIGTERM, "solver"), (signal.SIGKILL, "solver")])
def test_no_solver_outlives_the_coupler(tmp_path, sig, when):
    """`python -m coupler run` on the flap, signalled 0.3 s after its start (importing), 1 s after
    (setting up or connecting; measured: pimpleFoam is up by then) or as soon as pimpleFoam runs:
    no pimpleFoam of the case is left. SIGKILL, and SIGTERM while PETSc's own signal handler is
    installed (it calls MPI_Abort), run no code of the coupler: PR_SET_PDEATHSIG ends the solver."""
    coupler = coupler_run(flap_case_file(tmp_path, 200), "--quiet")
    fluid = tmp_path / "out" / "fluid"
    t0 = time.monotonic()
    if when == "solver":
        while not solver_pids(fluid) and time.monotonic() - t0 < 60 and coupler.poll() is None:
            time.sleep(0.02)
        assert solver_pids(fluid), coupler.communicate(timeout=60)[0]
    else:
        time.sleep(when)
    coupler.send_signal(sig)
    out, _ = coupler.communicate(timeout=60)
    assert coupler.returncode != 0, out
    assert gone(solver_pids(fluid), within=2.0), out
    control = fluid / "system" / "controlDict"
    m = re.search(r'address\s+"unix:([^"]+/fsi-[^"]+)"', control.read_text()) if control.exists() else None
    if m:   # removed by the coupler, or (it died running no code of its own) by the next link
        Link().close()
        assert not Path(m.group(1)).parent.exists()


def test_resume_needs_the_initial_interface(tmp_path):
    d = fake_case(tmp_path / "c", {"0": True})
    with pytest.raises(ValueError, match="initial interface geometry .* is missing"):
        restart.load_interface(d, (4, 3), (6, 3))
    restart.save_interface(d, np.zeros((4, 3)), np.ones((4, 3)), np.zeros((6, 3)))
    assert restart.load_interface(d, (4, 3), (6, 3))[1].sum() == 12.0
    with pytest.raises(ValueError, match="holds 4 faces and 6 points, the mesh 5 and 6"):
        restart.load_interface(d, (5, 3), (6, 3))
