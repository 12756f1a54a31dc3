"""The MPI in the coupler's process listens on no network interface (issue 17 item 6).

The dolfinx wheel's MPICH (UCX netmod) opens TCP listeners on 127.0.0.1 and on the machine's
external address at MPI_Init, even in a singleton. solid_fenicsx/mpi.py initialises MPI with
UCX_TLS=self,sm (and FI_PROVIDER=shm for the libfabric netmod): no TCP or UDP socket at all,
measured here with ``ss`` on a process that imported the solid room, against a process that
imported mpi4py alone."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("dolfinx_solver")

from solid_fenicsx.mpi import LOCAL_ONLY  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PYTHON = ROOT / ".venv" / "bin" / "python"


def listening(code: str) -> list[str]:
    """Local addresses of the TCP and UDP sockets a fresh Python running ``code`` listens on."""
    env = {k: v for k, v in os.environ.items() if k not in LOCAL_ONLY}
    env["PYTHONPATH"] = str(ROOT)
    child = subprocess.Popen([str(PYTHON), "-c", code + "\nprint('ready', flush=True)\nimport sys; sys.stdin.read()"],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    try:
        assert child.stdout.readline().strip() == "ready"
        out = subprocess.run(["ss", "-H", "-l", "-t", "-u", "-n", "-p"], capture_output=True, text=True).stdout
    finally:
        child.stdin.close()
        child.wait(timeout=30)
    mine = [ln.split() for ln in out.splitlines() if f"pid={child.pid}," in ln]
    return [f"{f[0]} {f[4]}" for f in mine]


@pytest.mark.skipif(shutil.which("ss") is None, reason="needs ss (iproute2) to list listening sockets")
def test_the_solid_rooms_mpi_opens_no_listener():
    bare = listening("from mpi4py import MPI")
    if not bare:
        pytest.skip("this machine's MPI opens no listener even unconfigured: nothing to compare")
    assert any(a.startswith("tcp") for a in bare), bare            # e.g. 127.0.0.1:N and <eth0>:M
    room = listening("import solid_fenicsx.participant\nimport os\n"
                     "assert not set(os.environ) & {'UCX_TLS', 'FI_PROVIDER'}, 'children would inherit it'")
    assert room == [], room


def test_the_callers_settings_win():
    """A variable the caller set is left alone (UCX_TLS=all, UCX's default, for a solid spread
    over several nodes), and the caller's value stays in the environment."""
    out = subprocess.run([str(PYTHON), "-c", "from solid_fenicsx import mpi; import os; "
                          "print(sorted(mpi._SET), os.environ['UCX_TLS'])"], capture_output=True, text=True,
                         cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT), UCX_TLS="all"))
    assert out.stdout.split() == ["['FI_PROVIDER']", "all"], out.stderr


def test_two_ranks_still_talk():
    venv = ROOT / ".venv" / "bin"
    out = subprocess.run([str(venv / "mpiexec"), "-n", "2", str(venv / "python"), "-c",
                          "from solid_fenicsx.mpi import MPI; c = MPI.COMM_WORLD; n = c.allreduce(1)\n"
                          "if c.rank == 0: print(n, c.size)"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["2", "2"], out.stdout
