"""The wall on M ranks: ``mpiexec -n M python -m solid_fenicsx.rank_worker ADDRESS``, started by
:class:`solid_fenicsx.ranks.WallOnRanks` in the coupler's process (issue 18 item 5).

Every rank builds the same :class:`FenicsxWallParticipant` on its ``COMM_WORLD`` and makes the
same calls (SPMD, as a wall run under ``mpiexec`` always did, docs/solid.md "Ordering and MPI").
Rank 0 alone talks to the coupler: it connects to the Unix socket ``ADDRESS`` (a 0700 folder of
the coupler's run), sends the token of ``FSI_SOLID_TOKEN`` as its first message, then receives
one command per contract call, broadcasts it, and sends back rank 0's result, or the first
error any rank raised. Inputs are read from rank 0 and outputs gathered there already
(interface.py), so the ranks need nothing else from the coupler.

Each rank dies with its launcher (``PR_SET_PDEATHSIG``), which dies with the coupler
(fluid_openfoam/launch.py): no rank outlives the run. A connection that breaks ends the ranks
(``MPI_Abort``)."""

from __future__ import annotations

import ctypes
import os
import signal
import socket
import sys
import time
import traceback
from multiprocessing.connection import Connection

LAST = ("finish", "abort")     # commands after which the ranks exit
TAG = 77                       # the tag of the commands rank 0 passes on
IDLE_S = 5e-4                  # s between two probes of a waiting rank
CHECK_S = 1.0                  # s between two checks that the coupler is alive, while waiting


def coupler_alive() -> bool:
    """The coupler's process (``FSI_SOLID_COUPLER_PID``, set by ranks.py) still runs."""
    try:
        os.kill(int(os.environ.get("FSI_SOLID_COUPLER_PID", "0")), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, ValueError):
        pass
    return True


def die_with_parent() -> None:
    """SIGKILL this rank when its launcher (mpiexec) dies (``PR_SET_PDEATHSIG``), and exit now
    if the coupler died before that was set (the launcher then went with it: measured, a
    coupler SIGKILLed while the ranks still imported MPI left them running without this)."""
    ctypes.CDLL(None).prctl(1, signal.SIGKILL, 0, 0, 0)      # PR_SET_PDEATHSIG
    if os.getppid() == 1 or not coupler_alive():
        os._exit(1)


if __name__ == "__main__":
    die_with_parent()          # first, before MPI's import (a second or more under load)

from .mpi import MPI  # noqa: E402


def connect(address: str) -> Connection:
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.connect(address)
    conn = Connection(sock.detach())
    conn.send_bytes(os.environ.pop("FSI_SOLID_TOKEN", "").encode())
    return conn


class Session:
    """The participant of this rank and the commands it answers (the contract's calls)."""

    def __init__(self):
        self.part = None

    def build(self, config: dict, source: str, key: str, case_dir, run_dir, resume):
        from .participant import FenicsxWallParticipant
        self.part = FenicsxWallParticipant(config=config, source=source, key=key)
        self.part.case_dir, self.part.run_dir = case_dir, run_dir
        if resume is not None:
            self.part.resume_at(*resume)
        return MPI.COMM_WORLD.size

    def call(self, name: str, args: tuple):
        if name == "build":
            return self.build(*args)
        if name == "timings":
            return dict(self.part.timings)
        return getattr(self.part, name)(*args)


def next_command(conn: Connection | None, comm):
    """Rank 0 reads the coupler's next command and sends it to every rank. The other ranks wait
    for it sleeping (a probe every IDLE_S), not in a blocking MPI call: MPICH busy-polls, and a
    rank spinning while the fluid solves takes a core from it (2 cores here; measured by
    cases/checks/rank_wait.py: 0.62 s of CPU per 1 s wait in bcast, 0.031 s probing)."""
    if comm.rank == 0:
        msg = conn.recv()
        for r in range(1, comm.size):
            comm.send(msg, dest=r, tag=TAG)
        return msg
    checked = time.monotonic()
    while not comm.iprobe(source=0, tag=TAG):
        time.sleep(IDLE_S)
        if time.monotonic() - checked > CHECK_S:
            if not coupler_alive():          # rank 0 and the launcher are gone too
                os._exit(1)
            checked = time.monotonic()
    return comm.recv(source=0, tag=TAG)


def serve(conn: Connection | None, comm) -> None:
    """Answer commands until ``finish`` or ``abort`` (rank 0 receives and replies)."""
    session = Session()
    while True:
        name, args = next_command(conn, comm)
        try:
            reply = ("ok", session.call(name, args))
        except Exception as exc:
            reply = ("error", f"rank {comm.rank}: {type(exc).__name__}: {exc}\n{traceback.format_exc()}")
        errors = [r[1] for r in comm.gather(reply if reply[0] == "error" else ("ok", None)) or []
                  if r[0] == "error"]
        if comm.rank == 0:
            conn.send(("error", errors[0]) if errors else reply)
        if name in LAST:
            return


def main(argv: list[str]) -> int:
    comm = MPI.COMM_WORLD
    conn = connect(argv[1]) if comm.rank == 0 else None
    try:
        serve(conn, comm)
    except (EOFError, OSError) as exc:        # the coupler went away: end every rank
        print(f"solid rank {comm.rank}: the coupler's connection broke ({exc!r})", file=sys.stderr, flush=True)
        comm.Abort(1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
