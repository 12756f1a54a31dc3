"""What one interface exchange costs at 1e4 and 1e5 points, in its three parts (issue 18 item 5;
docs/decisions.md, "Beyond one machine"). Writes build/bench/exchange.json and prints a table.

The fluid's interface travels in two hops today: the fluid's ranks gather it on the master rank
(fsiInterface.C, ``gatherOnMaster``; displacements are scattered back), and the master sends it
to the coupler over one socket (fluid_openfoam/protocol.py). Measured, each the median of
``REPEATS`` round trips:

  exchange_ms      the adapter's EXCHANGE command (fluid_openfoam/participant.py ``exchange``):
                   N displacements in, the pressure and viscous force of N faces out, on a box
                   whose floor is the coupled patch (fluid_openfoam/box_case.py), pimpleFoam on
                   1 and 2 ranks, Unix socket and TCP on 127.0.0.1. It includes what the adapter
                   does for the forces (grad U over the whole mesh) and the gather on 2 ranks.
  socket_ms        the same frames between the coupler's Link and a peer process that only
                   answers (no OpenFOAM): the socket alone, Unix and TCP.
  gather_ms        MPI alone, 2 ranks of the venv's MPICH on shared memory: the two force
                   fields (N x 3 each) gathered on rank 0 and the N x 3 displacements scattered
                   from it, as the adapter does (OpenFOAM uses Debian's OpenMPI: the same
                   memory traffic, another library).

    python -m cases.checks.exchange        (part of make bench-scaling)
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from cases import runner
from fluid_openfoam.box_case import PATCHES, write_box_mesh
from fluid_openfoam.case_setup import FluidCase, run_tool, write_case
from fluid_openfoam.participant import ADAPTER_LIB, OpenFOAMParticipant
from fluid_openfoam.protocol import Link

ROOT = runner.ROOT
RUNS = ROOT / "build" / "runs" / "exchange"
SIZES = {"1e4": 99, "1e5": 315}          # box floor nx = nz: (n + 1)^2 points, n^2 faces
REPEATS = 20
ADDRESSES = {"unix": None, "tcp": "tcp:127.0.0.1:0"}

PEER = r"""
import socket, struct, sys
import numpy as np
H = struct.Struct("<IIQ")
addr, token = sys.argv[1], sys.argv[2]
if addr.startswith("unix:"):
    s = socket.socket(socket.AF_UNIX); s.connect(addr[5:])
else:
    host, port = addr[4:].rsplit(":", 1); s = socket.create_connection((host, int(port)))
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
def send(kind, ncols, nrows, data): s.sendall(H.pack(kind, ncols, nrows) + data)
def recv(n):
    b = bytearray(n); v = memoryview(b); got = 0
    while got < n:
        k = s.recv_into(v[got:], n - got)
        if k == 0: sys.exit(0)
        got += k
    return b
t = f"CONNECT version=3 token={token}".encode(); send(3, 1, len(t), t)
while True:
    kind, ncols, nrows = H.unpack(recv(H.size))
    body = recv(nrows * (8 * ncols if kind == 1 else 1))
    if kind == 1:
        f = np.frombuffer(body, dtype=np.float64).copy()
        t = b"FORCES"; send(3, 1, len(t), t)
        send(1, 3, nrows, f.tobytes()); send(1, 3, nrows, f.tobytes())
"""

GATHER = r"""
import sys, time
import numpy as np
from solid_fenicsx.mpi import MPI
c = MPI.COMM_WORLD
n, repeats = int(sys.argv[1]), int(sys.argv[2])
counts = [n // c.size + (r < n % c.size) for r in range(c.size)]
mine = np.random.default_rng(c.rank).random((counts[c.rank], 3))
rows = [3 * k for k in counts]
whole = np.empty((n, 3)) if c.rank == 0 else None
times = []
for _ in range(repeats):
    c.Barrier(); t0 = time.perf_counter()
    for _f in range(2):                                  # pressure and viscous forces
        c.Gatherv(mine, [whole, rows] if c.rank == 0 else None, root=0)
    c.Scatterv([whole, rows] if c.rank == 0 else None, mine, root=0)     # displacements
    times.append(time.perf_counter() - t0)
if c.rank == 0:
    print(1e3 * float(np.median(times)))
"""


def box(n: int, ranks: int) -> Path:
    case = FluidCase(patches=dict(PATCHES), nu=1e-3, rho=1000.0, dt=1e-3, end_time=1.0,
                     inlet_velocity=(0.1, 0.0, 0.0), n_procs=ranks)

    def mesh(d: Path) -> None:
        write_box_mesh(d, n, n)
        run_tool(d, "blockMesh")
    return write_case(case, RUNS / f"box{n}_np{ranks}", mesh, "unix:/tmp/unset.sock", ADAPTER_LIB)


def median_ms(call, repeats: int = REPEATS) -> float:
    call()                                       # warm (first-touch allocations)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def adapter_exchange(case: Path, ranks: int, address: str | None) -> tuple[int, float]:
    p = OpenFOAMParticipant(case, moving=False, n_procs=ranks, address=address)
    try:
        npts = p.start()["fluid-points"].size
        disp = np.zeros((npts, 3))
        return npts, median_ms(lambda: p.exchange(disp))
    finally:
        p.finish()


def socket_alone(n: int, address: str | None) -> float:
    link = Link(address)
    peer = subprocess.Popen([sys.executable, "-c", PEER, link.address, link.token])
    try:
        link.accept(timeout=30.0)
        disp = np.zeros((n, 3))

        def round_trip():
            link.send_text("EXCHANGE")
            link.send_array(disp)
            link.recv_text("FORCES")
            link.recv_array(), link.recv_array()
        return median_ms(round_trip)
    finally:
        link.close()
        peer.wait(timeout=30)


def gather_alone(n: int) -> float:
    venv = Path(sys.prefix) / "bin"
    out = subprocess.run([str(venv / "mpiexec.gforker"), "-n", "2", sys.executable, "-c", GATHER, str(n),
                          str(REPEATS)], capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    if out.returncode != 0:
        raise RuntimeError(f"the MPI gather failed: {out.stderr[-2000:]}")
    return float(out.stdout.split()[-1])


def main() -> dict:
    rows = []
    for tag, n in SIZES.items():
        for ranks in (1, 2):
            case = box(n, ranks)
            for transport, address in ADDRESSES.items():
                load = os.getloadavg()[0]
                npts, ms = adapter_exchange(case, ranks, address)
                rows.append({"size": tag, "points": npts, "part": "exchange", "fluid_ranks": ranks,
                             "transport": transport, "ms": ms, "us_per_point": 1e3 * ms / npts, "load": load})
        npts = (n + 1) ** 2
        for transport, address in ADDRESSES.items():
            ms = socket_alone(npts, address)
            rows.append({"size": tag, "points": npts, "part": "socket", "fluid_ranks": None,
                         "transport": transport, "ms": ms, "us_per_point": 1e3 * ms / npts,
                         "load": os.getloadavg()[0]})
        ms = gather_alone(npts)
        rows.append({"size": tag, "points": npts, "part": "gather", "fluid_ranks": 2, "transport": "mpi",
                     "ms": ms, "us_per_point": 1e3 * ms / npts, "load": os.getloadavg()[0]})
    runner.print_table(rows, ["size", "points", "part", "fluid_ranks", "transport", "ms", "us_per_point", "load"])
    data = {"repeats": REPEATS, "cpus": os.cpu_count(),
            "note": "medians on a shared machine (load average beside each row): not quiet-machine timings",
            "rows": rows}
    print(f"wrote {runner.write_json('exchange', data)}")
    return data


if __name__ == "__main__":
    main()
