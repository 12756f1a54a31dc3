"""The FEniCSx wall on ``n_procs`` ranks, driven from the coupler's process (issue 18 item 5).

The wall of ``n_procs = 1`` runs inside the coupler's process. With ``n_procs = M > 1`` the
case runner gets this proxy instead (``FenicsxWallParticipant.from_config``): it starts M ranks
of the venv's MPICH (``solid_fenicsx/mpi.py``: ``mpiexec.gforker``, one machine, no listening
socket), each running the same wall (solid_fenicsx/rank_worker.py), and forwards every call of
the contract to rank 0 over a private Unix socket, one message per call, answered at once
(docs/decisions.md, the participant contract). The coupler's role is unchanged: it sees the
same interface meshes and arrays as from the serial wall, in the same order (the wet vertices
by input node index, whatever the partition: docs/solid.md).

As the fluid (fluid_openfoam/participant.py), the wall then computes in another process
(``Needs.separate_process``: a parallel scheme overlaps it with the fluid); ``solve_timeout``
bounds every wait and ``connect_timeout`` the start; a rank that dies or hangs is an error
naming the wall, how the launcher ended and its log's tail; the ranks die with the coupler
(launch.py, and each rank's own ``PR_SET_PDEATHSIG``)."""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from multiprocessing.connection import Connection
from pathlib import Path

import numpy as np

from coupler.participant import InterfaceMesh, Needs, Participant, ParticipantError, Window
from fluid_openfoam import launch        # solver processes that cannot outlive the coupler

from .mpi import rank_command

ROOT = Path(__file__).resolve().parent.parent
POLL_S = 0.05
GRACE_S = 30.0        # s for the ranks to answer finish / abort and exit


class WallOnRanks(Participant):
    """A :class:`FenicsxWallParticipant` (``template``, built but not started: it gives the
    name, data and checked table) run on ``n_procs`` ranks in other processes."""

    def __init__(self, template, n_procs: int):
        super().__init__()
        self.template = template
        self.name, self.reads, self.writes = template.name, dict(template.reads), dict(template.writes)
        self.n_procs = int(n_procs)
        self.needs = Needs(checkpoint=True, separate_process=True)
        self.connect_timeout = 120.0
        self.proc: subprocess.Popen | None = None
        self.conn: Connection | None = None
        self._dir: Path | None = None
        self._resume: tuple[float, int] | None = None
        self._meshes: dict[str, InterfaceMesh] = {}
        self._solving = False                # solve sent, its reply not read yet
        self._write = next(iter(self.writes))

    @property
    def log_path(self) -> Path:
        base = Path(self.run_dir) if self.run_dir is not None else Path(tempfile.gettempdir())
        return base / f"log.{self.name}"

    # -- process ------------------------------------------------------------------------------
    def _fail(self, cause: str) -> ParticipantError:
        """The error for the ranks, which are killed: the cause, how mpiexec ended, the log."""
        status = launch.describe_exit(self.proc.poll()) if self.proc is not None else "not started"
        if status == "still running":
            status = "killed by the coupler"
        self.kill()
        tail = ""
        if self.log_path.exists():
            tail = "\n".join(self.log_path.read_text(errors="replace").splitlines()[-30:])
        return ParticipantError(f"{self.name} (FEniCSx wall on {self.n_procs} ranks): {cause} [{status}]\n"
                                f"--- tail of {self.log_path} ---\n{tail}")

    def _listen(self) -> socket.socket:
        """A Unix socket in a fresh 0700 folder (named as the fluid's link folders, so a dead
        coupler's is swept by the next link: fluid_openfoam/protocol.py)."""
        self._dir = Path(tempfile.mkdtemp(prefix=f"fsi-{os.getpid()}-solid-"))
        server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        server.bind(str(self._dir / "solid.sock"))
        os.chmod(self._dir / "solid.sock", 0o600)
        server.listen(1)
        server.settimeout(POLL_S)
        return server

    def _accept(self, server: socket.socket, token: str) -> Connection:
        """Rank 0's connection within connect_timeout, its first message the run's token."""
        t0 = time.monotonic()
        while True:
            if self.proc.poll() is not None:
                raise self._fail("the ranks exited before connecting")
            if time.monotonic() - t0 > self.connect_timeout:
                raise self._fail(f"rank 0 did not connect within connect_timeout = {self.connect_timeout:g} s")
            try:
                client, _ = server.accept()
            except socket.timeout:
                continue
            client.setblocking(True)
            conn = Connection(client.detach())
            try:
                if conn.poll(5.0) and secrets.compare_digest(conn.recv_bytes(4096), token.encode()):
                    return conn
            except (EOFError, OSError):       # closed, or a first message over 4096 bytes
                pass
            conn.close()                      # not our rank 0: dropped, the wait goes on

    def _launch(self) -> None:
        server = self._listen()
        try:
            token = secrets.token_hex(16)
            env = dict(os.environ, FSI_SOLID_TOKEN=token, FSI_SOLID_COUPLER_PID=str(os.getpid()),
                       PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
            cmd = rank_command(self.n_procs, [sys.executable, "-m", "solid_fenicsx.rank_worker",
                                              str(self._dir / "solid.sock")])
            if shutil.which(cmd[0]) is None:
                raise ParticipantError(f"{self.name}: n_procs = {self.n_procs} needs the MPI launcher {cmd[0]!r}, "
                                       "which is not there (the venv's mpiexec.gforker, or FSI_SOLID_MPIEXEC)")
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self.proc = launch.spawn(cmd, self.log_path, Path.cwd(), env)
            self.conn = self._accept(server, token)
        finally:
            server.close()

    def _send(self, name: str, *args) -> None:
        try:
            self.conn.send((name, args))
        except (OSError, ValueError) as exc:
            raise self._fail(f"the link to rank 0 broke in {name} ({exc})") from None

    def _reply(self, name: str, timeout: float | None):
        """Rank 0's answer to ``name`` within ``timeout`` s (None: no limit)."""
        t0 = time.monotonic()
        while True:
            try:
                if self.conn.poll(POLL_S):
                    status, value = self.conn.recv()
                    break
            except (EOFError, OSError) as exc:
                raise self._fail(f"the link to rank 0 broke in {name} ({exc!r})") from None
            if self.proc.poll() is not None:
                raise self._fail(f"the ranks exited during {name}")
            if timeout is not None and time.monotonic() - t0 > timeout:
                raise self._fail(f"no reply to {name} within {timeout:g} s (solve_timeout)")
        if status == "error":
            raise self._fail(f"{name} failed on a rank: {value}")
        return value

    def _call(self, name: str, *args, timeout: float | None = None):
        self._send(name, *args)
        return self._reply(name, self.solve_timeout if timeout is None else timeout)

    # -- contract -----------------------------------------------------------------------------
    def resume_at(self, t: float, index: int) -> None:
        self.template.run_dir = self.run_dir
        self.template.resume_at(t, index)         # the restart file's checks, here and now
        self._resume = (float(t), int(index))

    def start(self) -> dict[str, InterfaceMesh]:
        t0 = time.perf_counter()
        try:
            self._launch()
            tpl = self.template
            size = self._call("build", tpl._config, *tpl._where, getattr(tpl, "case_dir", None),
                              self.run_dir, self._resume, timeout=self.connect_timeout)
            if size != self.n_procs:
                raise self._fail(f"mpiexec started {size} ranks, n_procs = {self.n_procs}")
            self._meshes = self._call("start", timeout=self.connect_timeout)
        except BaseException:
            self.kill()
            raise
        self.timings["start"] = time.perf_counter() - t0
        return self._meshes

    def initial_data(self):
        mesh = next(iter(self._meshes.values()), None)
        return {} if mesh is None else {self._write: np.zeros((mesh.size, 3))}

    def solve_begin(self, window: Window, inputs) -> None:
        self._send("solve", window, dict(inputs or {}))
        self._solving = True

    def solve_end(self):
        self._solving = False
        return self._reply("solve", self.solve_timeout)

    def save_state(self) -> None:
        self._call("save_state")

    def restore_state(self) -> None:
        self._call("restore_state")

    def accept(self, window: Window) -> None:
        self._call("accept", window)

    def rank_timings(self) -> dict[str, float]:
        """The wall's own per-hook seconds, measured on rank 0."""
        return self._call("timings")

    def _end(self, name: str, *args) -> None:
        if self.conn is None or self.proc is None or self.proc.poll() is not None:
            self.kill()
            return
        try:
            if self._solving:                 # an abort between solve_begin and solve_end
                self._solving = False
                self._reply("solve", GRACE_S)
            self._call(name, *args, timeout=GRACE_S)
            self.proc.wait(timeout=GRACE_S)
            launch.forget(self.proc)
        except (ParticipantError, subprocess.TimeoutExpired):
            self.kill()
            if name == "finish":
                raise
        finally:
            self._close()

    def finish(self) -> None:
        self._end("finish")

    def abort(self, reason: str) -> None:
        self._end("abort", reason)

    def kill(self) -> None:
        """End every rank now (SIGKILL to mpiexec's group and every process below it)."""
        try:
            launch.kill(self.proc)
        except Exception:
            pass
        self._close()

    def _close(self) -> None:
        if self.conn is not None:
            try:
                self.conn.close()
            except OSError:
                pass
            self.conn = None
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None
