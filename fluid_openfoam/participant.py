"""The OpenFOAM participant: launches pimpleFoam with the fsiSocketCoupler function object and
drives it over the socket link (fluid_openfoam/protocol.py) through the participant contract.
Each contract call is one command on the link (the words: fluid_openfoam/commands.py), done by
the adapter when it arrives: a checkpoint is taken in ``save_state``, a window is written in
its own ``accept``.

Interface meshes (all coupled patches concatenated, in the adapter's patch and rank order):
  ``<name>-faces``   face centres (+ area vectors): where forces live
  ``<name>-points``  patch points: where displacements are applied
Data written: ``Force`` (pressure + viscous, N; per unit depth for a 2-D case), its two
parts ``PressureForce`` and ``ViscousForce``, and ``Traction`` (force / face area, Pa: map it
consistently, for solids whose quadratic elements need a smooth load rather than nodal forces). Data read: ``Displacement`` (absolute, from the
initial mesh, m).

A 2-D case (``two_d=True``) is one cell thick: forces are divided by the mesh depth, and the
displacement's z component is zeroed (front and back points then move alike, as the coupler's
2-D mapping gives both the same x-y value).

Failures become :class:`ParticipantError` naming the participant, the cause, how the process
ended (exit code or signal), OpenFOAM's FOAM FATAL line and the tail of the solver log: a solver
crash (noticed within the link's poll interval, 50 ms, whatever the socket error), a solver
that sends nothing for ``solve_timeout`` s (hung or stopped: killed), one that does not connect
within ``connect_timeout`` s, a library that failed to load (OpenFOAM only prints "Could not
load" and carries on: caught here), a misspelt patch (the adapter sends the message before any
time step). The solver cannot outlive the coupler (fluid_openfoam/launch.py), and ``start()``
kills it when it is interrupted.

Resume (``resume_at(t, index)`` before ``start()``): no case is generated; pimpleFoam starts
from the complete time folder of ``t`` (fluid_openfoam/restart.py).
"""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from coupler.participant import InterfaceMesh, Needs, Participant, ParticipantError, Window

from . import commands as cmd
from . import config as fluid_config
from . import launch, restart
from .case_setup import foam_env, set_link
from .protocol import Link, LinkClosed, LinkTimeout

ROOT = Path(__file__).resolve().parent.parent
ADAPTER_LIB = ROOT / "build" / "lib" / "libfsiSocketCoupler.so"
MPIRUN = "/usr/bin/mpirun.openmpi"


def log_tail(path: Path, n: int = 30) -> str:
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError:
        return "(no solver log)"
    return "\n".join(lines[-n:])


def fatal_message(path: Path) -> str:
    """The first line of OpenFOAM's last FOAM FATAL (IO) ERROR in the log, or ''."""
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError:
        return ""
    for i in range(len(lines) - 1, -1, -1):
        if "FOAM FATAL" in lines[i]:
            rest = [ln.strip() for ln in lines[i + 1:i + 4] if ln.strip()]
            return rest[0] if rest else lines[i].strip()
    return ""


class OpenFOAMParticipant(Participant):
    """pimpleFoam under the coupler's control.

    ``case_dir`` must hold a complete case written by :func:`fluid_openfoam.case_setup.write_case`
    (its controlDict names the fsiSocketCoupler function object). ``n_procs`` > 1 runs
    ``mpirun.openmpi -np N pimpleFoam -parallel`` on a decomposed case.
    """

    SCHEMA = fluid_config.SCHEMA   # the case-file table (fluid_openfoam/config.py)

    @classmethod
    def from_config(cls, name: str, params: dict, case_dir=None) -> "OpenFOAMParticipant":
        """Construct (nothing started) from the case-file table, the run's ``dt`` included:
        the generator writes the case for that deltaT, with the table's mesh motion."""
        p = fluid_config.validate(params, str(case_dir or "<case>"), f"participants.{name}")
        obj = cls(p["work_dir"], name=name, n_procs=p["n_procs"], two_d=p["two_d"], moving=p["moving"],
                  address=p["address"] or None, allow_remote=p["allow_remote"])
        if p["generator"]:
            obj.generator = (p["generator"], fluid_config.generator_arguments(p))
        return obj

    def __init__(self, case_dir: Path, name: str = "fluid", n_procs: int = 1, two_d: bool = False,
                 moving: bool = True, address: str | None = None, solver: str = "pimpleFoam",
                 connect_timeout: float = 120.0, solve_timeout: float | None = None,
                 allow_remote: bool = False):
        super().__init__()
        self.generator: tuple[str, dict] | None = None
        self.case_dir = Path(case_dir).resolve()
        self.name = name
        self.n_procs = n_procs
        self.two_d = two_d
        self.solver = solver
        self.connect_timeout = connect_timeout   # s for pimpleFoam to connect and send its HELLO
        self._solve_timeout = solve_timeout
        self.address = address                   # None: a Unix socket in a private directory
        self.allow_remote = allow_remote
        self.resume: tuple[float, int] | None = None   # set by resume_at
        self.reads = {"Displacement": f"{name}-points"} if moving else {}
        self.writes = {"Force": f"{name}-faces", "PressureForce": f"{name}-faces",
                       "ViscousForce": f"{name}-faces", "Traction": f"{name}-faces"}
        self.needs = Needs(checkpoint=True, separate_process=True)
        self.log_path = self.case_dir / f"log.{solver}"
        self.proc: subprocess.Popen | None = None
        self.link: Link | None = None
        self.patches: list[dict] = []
        self.hello: dict[str, str] = {}
        self.depth = 1.0
        self._in_solve = False                 # SOLVE sent, FORCES not yet received
        self._time_checked = False             # the first window's start against the fluid's time
        self.last_written: str | None = None   # time of the state an abort left on disk

    # -- process -----------------------------------------------------------------------------
    def _alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def _fail(self, cause: str) -> ParticipantError:
        """The error for a failed solver, which is killed: its name, case, the cause, how the
        process ended, OpenFOAM's FOAM FATAL line and the log tail."""
        status = launch.describe_exit(self.exit_status()) if self.proc is not None else "not started"
        if status == "still running":
            status = "killed by the coupler"
        self.kill()
        fatal = fatal_message(self.log_path)
        cause = f"{cause} [{status}]" + (f": {fatal}" if fatal else "")
        return ParticipantError(f"{self.name} ({self.solver} in {self.case_dir}): {cause}\n"
                                f"--- tail of {self.log_path} ---\n{log_tail(self.log_path)}")

    def exit_status(self, grace_s: float = 0.5) -> int | None:
        """The solver's return code; a solver whose link just broke is given ``grace_s`` to
        finish dying (its socket closes before its exit status exists). None: still running."""
        try:
            return self.proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            return None

    def _broken(self, exc: LinkClosed) -> ParticipantError:
        """The error for a link that failed while waiting on the solver."""
        if isinstance(exc, LinkTimeout):
            return self._fail(f"no reply within {self.link.timeout:g} s (solve_timeout): the solver "
                              "hangs (stopped, deadlocked, or far slower than that)")
        return self._fail(str(exc))

    def kill(self) -> None:
        """Contract hook: end the solver now (SIGKILL to its process group, reaped within 1 s)
        and close the link (its socket and private directory removed). Safe to call any time,
        from a signal handler too; never raises."""
        try:
            launch.kill(self.proc)
        except Exception:
            pass
        if self.link is not None:
            self.link.close()

    def _check_log_for_load_failure(self) -> None:
        text = self.log_path.read_text(errors="replace") if self.log_path.exists() else ""
        if "Could not load" in text or "Unknown function type fsiSocketCoupler" in text:
            raise self._fail(f"the adapter library {ADAPTER_LIB} could not be loaded "
                             "(run `make setup`)")

    def _generate(self) -> None:
        """Write the case with the generator (its parameters were checked at validation)."""
        target, params = self.generator
        try:
            fn = fluid_config.generator_function(target)
            fn(self.case_dir, **params)
        except (ImportError, AttributeError, TypeError, ValueError, RuntimeError, OSError) as exc:
            raise ParticipantError(f"{self.name}: the generator {target!r} failed: {exc}") from None

    def resume_at(self, t: float, index: int) -> None:
        """Contract hook, before :meth:`start`: continue from the complete time folder of time
        ``t`` (the end of window ``index``) instead of writing a fresh case
        (fluid_openfoam/restart.py)."""
        self.resume = (float(t), int(index))

    def _prepare_case(self) -> None:
        """The case on disk as this start needs it: generated (or resumed), its initial folder
        marked complete, an empty ``<case>.foam`` marker for ParaView, pointed at this run's link."""
        if self.generator is not None and self.resume is None:
            self._generate()
        if not ADAPTER_LIB.exists():
            raise ParticipantError(f"{self.name}: adapter library {ADAPTER_LIB} missing: run `make setup`")
        if not (self.case_dir / "system" / "controlDict").exists():
            raise ParticipantError(f"{self.name}: no OpenFOAM case in {self.case_dir} (system/controlDict missing)")
        self._check_decomposed()
        if self.resume is not None:
            try:
                restart.prepare_resume(self.case_dir, self.n_procs, *self.resume)
            except ValueError as exc:
                raise ParticipantError(f"{self.name}: cannot resume the fluid in {self.case_dir}: {exc}") from None
        else:
            for stale in self.case_dir.glob("processor*/[0-9]*"):
                if stale.name != "0":
                    shutil.rmtree(stale)
            restart.mark_start(self.case_dir, self.n_procs)
        (self.case_dir / f"{self.case_dir.name}.foam").touch()     # what ParaView's reader opens
        self.link = Link(self.address, alive=self._alive, allow_remote=self.allow_remote,
                         timeout=self.connect_timeout)
        set_link(self.case_dir, address=f'"{self.link.address}"', token=f'"{self.link.token}"',
                 connectTimeout=f"{self.connect_timeout:g}")

    def _check_decomposed(self) -> None:
        """``n_procs`` > 1 needs the case decomposed into exactly that many processor folders
        (a generator does it; an existing case may have been decomposed for another count)."""
        if self.n_procs <= 1:
            return
        found = sorted(p.name for p in self.case_dir.glob("processor[0-9]*") if p.is_dir())
        if len(found) != self.n_procs:
            raise ParticipantError(
                f"{self.name}: n_procs = {self.n_procs}, but {self.case_dir} is decomposed into "
                f"{len(found)} processor folder(s) ({', '.join(found) or 'none'}): run decomposePar "
                f"with numberOfSubdomains {self.n_procs}, or give the participant a generator")

    def _command(self) -> list[str]:
        if self.n_procs > 1:
            return [MPIRUN, "--allow-run-as-root", "-np", str(self.n_procs), "--bind-to", "none",
                    self.solver, "-parallel", "-case", str(self.case_dir)]
        return [self.solver, "-case", str(self.case_dir)]

    def start(self) -> dict[str, InterfaceMesh]:
        """Prepare the case, launch the solver (launch.py: it cannot outlive the coupler), wait
        for its connection and read its interface. Any failure or interrupt kills it first."""
        try:
            self._prepare_case()
            env = foam_env()
            env["PWD"] = str(self.case_dir)
            self.proc = launch.spawn(self._command(), self.log_path, self.case_dir, env)
            self._connect()
            meshes = self._read_hello()
        except LinkClosed as exc:
            raise self._broken(exc) from None
        except BaseException:
            self.kill()
            raise
        self.link.timeout = self._solve_timeout
        return meshes

    @property
    def solve_timeout(self) -> float | None:
        """s the coupler waits for any reply of the solver (a step, a write); None: no limit.
        May be set at any time (a limit derived from the first windows)."""
        return self._solve_timeout

    @solve_timeout.setter
    def solve_timeout(self, seconds: float | None) -> None:
        self._solve_timeout = seconds
        if self.link is not None and self.hello:
            self.link.timeout = seconds

    def _connect(self) -> None:
        """Wait for the adapter's connection (within connect_timeout), the version it speaks."""
        t0 = time.monotonic()
        while True:
            try:
                self.link.accept(timeout=1.0)
                break
            except LinkClosed as exc:
                self._check_log_for_load_failure()
                notes = "".join(f"; {n}" for n in self.link.dropped)
                if not self._alive():
                    raise self._fail(f"the solver exited before connecting ({exc}){notes}") from None
                if time.monotonic() - t0 > self.connect_timeout:
                    raise self._fail(f"the solver did not connect within connect_timeout = "
                                     f"{self.connect_timeout:g} s{notes}") from None
        version = int(self.link.peer.get("version", 0))
        if version != cmd.PROTOCOL_VERSION:
            raise self._fail(f"the adapter library {ADAPTER_LIB} speaks protocol version {version}, "
                             f"this coupler {cmd.PROTOCOL_VERSION} (run `make setup`)")

    def _read_hello(self) -> dict[str, InterfaceMesh]:
        _, self.hello = self.link.recv_text(cmd.HELLO)
        centres, areas, points = [], [], []
        for _ in range(int(self.hello["patches"])):
            _, kv = self.link.recv_text(cmd.PATCH)
            cf, sf, pts = self.link.recv_array(), self.link.recv_array(), self.link.recv_array()
            fc, pc = self.link.recv_array(), self.link.recv_array()
            self.patches.append({"name": kv["name"], "faces": len(cf), "points": len(pts),
                                 "face_counts": fc, "point_counts": pc})
            centres.append(cf), areas.append(sf), points.append(pts)
        centres, areas, self.points0 = self._initial_geometry(np.vstack(centres), np.vstack(areas),
                                                              np.vstack(points))
        self.monitors = [self.hello[f"monitor{i}"] for i in range(int(self.hello.get("monitors", 0)))]
        self.monitor_forces = {m: np.zeros(3) for m in self.monitors}
        if self.two_d:
            self.depth = float(self.points0[:, 2].max() - self.points0[:, 2].min())
            if not self.depth > 0:
                raise self._fail("two_d=True but the interface patch has no thickness in z")
        # Traction = force / face area (Pa); a 2-D case divides the force by the depth and the
        # area by it too, so tractions are the same either way
        self.face_areas = np.linalg.norm(areas, axis=1) / self.depth
        depth = self.depth if self.two_d else None
        return {f"{self.name}-faces": InterfaceMesh(f"{self.name}-faces", centres, areas, depth),
                f"{self.name}-points": InterfaceMesh(f"{self.name}-points", self.points0, None, depth)}

    def _initial_geometry(self, centres, areas, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The interface of the initial mesh: as sent on a fresh start (and kept in the case,
        restart.INTERFACE); on a resume the adapter sends the moved mesh, and the kept one is
        used, so that mappings and displacements (from the initial mesh) are the run's."""
        if self.resume is None:
            restart.save_interface(self.case_dir, centres, areas, points)
            return centres, areas, points
        try:
            kept = restart.load_interface(self.case_dir, centres.shape, points.shape)
        except ValueError as exc:
            raise self._fail(f"cannot resume: {exc}") from None
        return kept

    @property
    def dt(self) -> float:
        return float(self.hello["deltaT"])

    # -- contract: one command per call, done by the adapter when it arrives -------------------
    def _ask(self, command: str) -> None:
        """Send ``command`` and wait for the adapter's OK (it has done what was asked)."""
        try:
            self.link.send_text(command)
            self.link.recv_text(cmd.OK)
        except LinkClosed as exc:
            raise self._broken(exc) from None

    def save_state(self) -> None:
        """SAVE: the adapter checkpoints the fields, mesh and time now (a window start)."""
        self._ask(cmd.SAVE)

    def restore_state(self) -> None:
        """RESTORE: the adapter rolls back to the last SAVE now."""
        self._ask(cmd.RESTORE)

    def _send_displacements(self, disp: np.ndarray | None) -> None:
        k = 0
        for p in self.patches:
            if disp is None:
                self.link.send_array(np.zeros((0, 3)))
            else:
                self.link.send_array(disp[k:k + p["points"]])
            k += p["points"]

    def _displacement_input(self, inputs: dict[str, np.ndarray]) -> np.ndarray | None:
        d = inputs.get("Displacement")
        if d is None:
            return None
        d = np.asarray(d, dtype=float)
        if d.shape[1] == 2:
            d = np.column_stack([d, np.zeros(len(d))])
        if d.shape != self.points0.shape:
            raise ParticipantError(f"{self.name}: Displacement has shape {d.shape}, the interface has "
                                   f"{self.points0.shape[0]} points")
        if self.two_d:
            d = d.copy()
            d[:, 2] = 0.0
        return d

    def solve_begin(self, window: Window, inputs: dict[str, np.ndarray]) -> None:
        """SOLVE + displacements: pimpleFoam solves one step; nothing is waited for here."""
        if abs(window.dt - self.dt) > 1e-12 * self.dt:
            raise self._fail(f"the coupling window is {window.dt} s but the OpenFOAM case has "
                             f"deltaT {self.dt} s (system/controlDict): one fluid step per window")
        if not self._time_checked:
            self._check_start_time(window)
        disp = self._displacement_input(inputs)
        try:
            self.link.send_text(cmd.SOLVE)
            self._send_displacements(disp)
        except LinkClosed as exc:
            raise self._broken(exc) from None
        self._in_solve = True

    def _check_start_time(self, window: Window) -> None:
        """The first window starts where the fluid is (its start time, or the resumed one)."""
        t = float(self.hello["time"])
        if abs(window.t_start - t) > 1e-6 * self.dt:
            raise self._fail(f"the first window starts at t = {window.t_start:.12g} s but the fluid "
                             f"case is at t = {t:.12g} s (its startTime; a resumed fluid continues "
                             "from its time folder)")
        self._time_checked = True

    def recv_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """The force frames of one step: pressure and viscous parts per face (N, per unit
        depth in 2-D); monitor-patch totals go to :attr:`monitor_forces`."""
        fp, fv = [], []
        for _ in self.patches:
            fp.append(self.link.recv_array())
            fv.append(self.link.recv_array())
        totals = self.link.recv_array()
        scale = 1.0 / self.depth if self.two_d else 1.0
        self.monitor_forces = {m: totals[i] * scale for i, m in enumerate(self.monitors)}
        return np.vstack(fp) * scale, np.vstack(fv) * scale

    def solve_end(self) -> dict[str, np.ndarray]:
        """Wait for the step: FORCES + force frames, sent by the adapter after the step."""
        try:
            self.link.recv_text(cmd.FORCES)
            self._in_solve = False
            fp, fv = self.recv_forces()
        except LinkClosed as exc:
            raise self._broken(exc) from None
        f = fp + fv
        return {"Force": f, "PressureForce": fp, "ViscousForce": fv, "Traction": f / self.face_areas[:, None]}

    def accept(self, window: Window) -> None:
        """ACCEPT: the step is accepted; with ``window.write`` the adapter writes the fields now
        (their cost is this window's)."""
        self._ask(f"{cmd.ACCEPT} write={int(window.write)}")

    def positions(self) -> np.ndarray:
        """POSITIONS: current coordinates of the interface points (between windows only)."""
        try:
            self.link.send_text(cmd.POSITIONS)
            return np.vstack([self.link.recv_array() for _ in self.patches])
        except LinkClosed as exc:
            raise self._broken(exc) from None

    def exchange(self, disp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """EXCHANGE: the link alone, for benchmarks: displacements in (not applied), the
        forces of the current state out (between windows only)."""
        try:
            self.link.send_text(cmd.EXCHANGE)
            self._send_displacements(disp)
            return self.recv_forces()
        except LinkClosed as exc:
            raise self._broken(exc) from None

    def finish(self) -> None:
        """FINISH: end the run (the last window's accept wrote it)."""
        if self.proc is None:
            return
        try:
            if self._alive():
                self.link.send_text(cmd.FINISH)
                self.link.recv_text(cmd.BYE)
                self.proc.wait(timeout=60)
        except (LinkClosed, subprocess.TimeoutExpired) as exc:
            raise self._fail(f"did not finish cleanly ({exc})") from None
        if self.proc.returncode != 0:
            raise self._fail("the solver did not end cleanly after FINISH")
        self.kill()
        self.proc = None

    def abort(self, reason: str) -> None:
        """ABORT: stop after an error elsewhere. If the solver still listens it goes back to
        the last accepted window (rolling back to the SAVE of the window it was in) and writes
        it (:attr:`last_written`: its time; None when an unaccepted step had no checkpoint and
        nothing was written); then, or otherwise, or when interrupted, it is killed."""
        try:
            if self._alive() and self.link is not None and self.link.conn is not None:
                self._abort_run()
        finally:
            self.kill()
            self.proc = None

    def _abort_run(self) -> None:
        """ABORT on a live link (waits at most solve_timeout per reply)."""
        try:
            if self._in_solve:   # the solver is still on its step: let it finish
                self.link.recv_text(cmd.FORCES)
                self.recv_forces()
            self.link.send_text(cmd.ABORT)
            _, kv = self.link.recv_text(cmd.BYE)
            self.proc.wait(timeout=30)
            self.last_written = kv.get("time")
        except (LinkClosed, subprocess.TimeoutExpired, OSError):
            pass
