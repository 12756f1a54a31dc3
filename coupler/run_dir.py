"""The output directory of a run: what lives there, one run at a time, and nothing of an earlier
run lost unless asked.

Layout of ``<output_dir>`` (the coupler's own files; participants add theirs, e.g. the fluid's
OpenFOAM case)::

    run.lock            the owner of the directory while a run is on (pid, host, since, command)
    run.json            the last run: case, mode, pid, start and end, status
    history.h5          the per-window history (coupler/history.py)
    watch_<name>.csv    watch points; data.h5: recorded data (coupler/observers.py)
    coupler_state.npz   the coupler's state at the last write window (coupler/resume.py)
    restart/<name>/     restart data of participants that have no output place of their own

A run opens the directory in one of three modes: ``new`` (the default: a directory holding
anything but a stale lock is refused, naming --resume and --overwrite), ``overwrite`` (the
coupler's own files of the earlier run are removed first, the state file before anything else)
and ``resume`` (the state file must be there). The lock is created atomically (O_CREAT|O_EXCL);
a second run on a locked directory stops at once, naming the holder and touching nothing; the
lock of a process that is gone (its pid is dead, a zombie, or reused by a younger process) is
taken over with a note.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import sys
import tempfile
import time
from pathlib import Path

LOCK = "run.lock"
MARKER = "run.json"
STATE = "coupler_state.npz"
HISTORY = "history.h5"
RECORD = "data.h5"
RESTART = "restart"
WATCH_GLOB = "watch_*.csv"
MODES = ("new", "overwrite", "resume")
_TAKEOVER = LOCK + ".takeover"
_UNREADABLE_GRACE_S = 10.0   # an unreadable lock younger than this is being written


class RunDirError(RuntimeError):
    """The output directory cannot be used as asked (locked, holding an earlier run, not
    writable, nothing to resume); the message names the directory and what to do."""


class ResumeError(RunDirError):
    """The run in the output directory cannot be continued with this case file."""


def _proc_stat(pid: int) -> tuple[str, int] | None:
    """(state letter, start time in clock ticks since boot) of a process from /proc, or None."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rfind(")") + 2:].split()
    return fields[0], int(fields[19])


def _alive(holder: dict) -> bool:
    """Whether the process that wrote ``holder`` still runs (a lock of another host is taken
    as alive: its process cannot be checked from here)."""
    if holder.get("host") != socket.gethostname():
        return True
    pid = int(holder.get("pid", -1))
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    stat = _proc_stat(pid)
    if stat is None:
        return True
    state, started = stat
    return state not in ("Z", "X") and holder.get("proc_start") in (None, started)


def _describe(holder: dict) -> str:
    """``pid <pid> on <host> since <time> (<command>)`` of a lock's content."""
    since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(holder.get("started", 0)))
    cmd = holder.get("command")
    return f"pid {holder.get('pid')} on {holder.get('host')} since {since}" + (f" ({cmd})" if cmd else "")


class Lock:
    """``<dir>/run.lock``: created with O_CREAT|O_EXCL, holding this process's pid, host, start
    time and command line; removed by :meth:`release` (only by its owner)."""

    def __init__(self, directory: Path, echo=None):
        self.path = Path(directory) / LOCK
        self.echo = echo or (lambda line: print(line, file=sys.stderr))
        stat = _proc_stat(os.getpid())
        self.mine = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time(),
                     "proc_start": stat[1] if stat else None, "command": " ".join(sys.argv)}
        self.held = False

    def acquire(self) -> None:
        """Take the lock, or raise :class:`RunDirError` naming the holder."""
        for _ in range(3):
            if self._create():
                self.held = True
                return
            holder = self._holder()
            if holder is not None and _alive(holder):
                raise RunDirError(f"{self.path.parent}: in use by another run: {_describe(holder)} "
                                  f"(lock file {self.path}); wait for it to end or stop it, or use another --output")
            self._take_over(holder)
        raise RunDirError(f"{self.path.parent}: another run took the lock while its stale lock was being replaced")

    def _create(self) -> bool:
        """Create the lock file with this process's data; False if it exists."""
        try:
            fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            return False
        except OSError as exc:
            raise RunDirError(f"{self.path.parent}: output directory not writable: {exc.strerror}") from None
        try:
            os.write(fd, json.dumps(self.mine).encode())
            os.fsync(fd)
        except OSError as exc:
            os.close(fd)
            os.unlink(self.path)
            raise RunDirError(f"{self.path}: cannot write the lock file: {exc.strerror}") from None
        os.close(fd)
        return True

    def _holder(self) -> dict | None:
        """The lock's content; None when it stays unreadable for the grace time (a run that
        died while writing it); a lock being written now is reported as held."""
        for _ in range(10):
            try:
                return json.loads(self.path.read_text())
            except FileNotFoundError:
                return {}
            except (OSError, ValueError):
                time.sleep(0.05)
        try:
            age = time.time() - self.path.stat().st_mtime
        except OSError:
            return {}
        return None if age > _UNREADABLE_GRACE_S else {"pid": "?", "host": "?", "started": time.time()}

    def _take_over(self, holder: dict | None) -> None:
        """Remove a stale lock, under a second exclusive file so that two runs cannot both
        replace it; says whose lock it was."""
        mutex = self.path.with_name(_TAKEOVER)
        try:
            fd = os.open(mutex, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            if time.time() - mutex.stat().st_mtime > _UNREADABLE_GRACE_S:
                mutex.unlink(missing_ok=True)
            time.sleep(0.1)
            return
        os.close(fd)
        try:
            again = self._holder()
            if again == holder and holder != {}:
                who = _describe(holder) if holder else "an unreadable lock"
                self.echo(f"note: {self.path.parent}: taking over the stale lock of {who}: that process is gone")
                self.path.unlink(missing_ok=True)
        finally:
            mutex.unlink(missing_ok=True)

    def release(self) -> None:
        """Remove the lock if this process holds it."""
        if not self.held:
            return
        try:
            if json.loads(self.path.read_text()).get("pid") == self.mine["pid"]:
                self.path.unlink()
        except (OSError, ValueError):
            pass
        self.held = False


def check_writable(directory: Path) -> None:
    """The output directory can be created and written: a probe file is created and removed in
    it, or in its nearest existing parent when it does not exist yet (nothing else is made)."""
    directory = Path(directory)
    base = directory
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise RunDirError(f"{directory}: output directory cannot be created: {base} is not a directory")
    try:
        fd, probe = tempfile.mkstemp(prefix=".fsi-probe-", dir=base)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise RunDirError(f"{directory}: output directory not writable ({base}: {exc.strerror})") from None


def earlier_run(directory: Path) -> list[str]:
    """Names in the directory other than the lock: what an earlier run left there."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    return sorted(p.name for p in directory.iterdir() if p.name not in (LOCK, _TAKEOVER)
                  and not p.name.startswith(".fsi-probe-"))


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` under a temporary name, fsync it and rename it into place:
    the file is the old one or the new one, never half of one."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class RunDir:
    """One run's use of its output directory (a context manager): :meth:`open` checks that it
    can be written, takes the lock, and applies the mode (module docstring); :meth:`close`
    records the run's status in ``run.json`` and releases the lock."""

    def __init__(self, path, mode: str = "new", case: str = "", echo=None):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.path, self.mode, self.case = Path(path), mode, str(case)
        self.echo = echo or (lambda line: print(line, file=sys.stderr))
        self.lock = Lock(self.path, self.echo)
        self.started = time.time()

    @property
    def state_path(self) -> Path:
        """The coupler's state file of this directory (coupler/resume.py)."""
        return self.path / STATE

    def __enter__(self) -> "RunDir":
        self.open()
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self.close("done" if exc is None else f"stopped: {type(exc).__name__}: {exc}")

    def open(self) -> None:
        """Probe, create, lock, apply the mode, mark the run as running (RunDirError if not)."""
        check_writable(self.path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise RunDirError(f"{self.path}: cannot create the output directory: {exc.strerror}") from None
        self.lock.acquire()
        try:
            self._apply_mode()
            self._mark("running")
        except BaseException:
            self.lock.release()
            raise

    def _apply_mode(self) -> None:
        """Refuse an earlier run (new), remove the coupler's files of it (overwrite), or find
        the state to continue from (resume)."""
        earlier = earlier_run(self.path)
        if self.mode == "new" and earlier:
            shown = ", ".join(earlier[:6]) + (", ..." if len(earlier) > 6 else "")
            raise RunDirError(f"{self.path}: holds an earlier run ({shown}): give --resume to continue it, "
                              "--overwrite to replace it, or another --output")
        if self.mode == "overwrite":
            self.clear()
        if self.mode == "resume" and not self.state_path.is_file():
            raise RunDirError(f"{self.path}: nothing to resume: no {STATE} (a run writes it at every write "
                              "window, [run] write_interval); run without --resume")

    def clear(self) -> None:
        """Remove the coupler's own files of an earlier run, the state first (a half-cleared
        directory can never be resumed); participants' outputs are theirs to replace."""
        for p in [self.state_path, self.path / HISTORY, self.path / RECORD, self.path / MARKER,
                  *sorted(self.path.glob(WATCH_GLOB)), self.path / RESTART]:
            try:
                if p.is_dir() and not p.is_symlink():
                    shutil.rmtree(p)
                else:
                    p.unlink(missing_ok=True)
            except OSError as exc:
                raise RunDirError(f"{p}: cannot remove the earlier run's file (--overwrite): {exc.strerror}") from None

    def _mark(self, status: str) -> None:
        """``run.json``: this run's case, mode, process, start (and end) and ``status``."""
        marker = {"case": self.case, "mode": self.mode, "pid": os.getpid(), "host": socket.gethostname(),
                  "started": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(self.started)), "status": status}
        if status != "running":
            marker["ended"] = time.strftime("%Y-%m-%d %H:%M:%S")
        write_atomic(self.path / MARKER, (json.dumps(marker, indent=2) + "\n").encode())

    def close(self, status: str = "done") -> None:
        """Record how the run ended and release the lock (errors writing the marker are
        ignored: the run's own error is the one to report)."""
        if not self.lock.held:
            return
        try:
            self._mark(status)
        except OSError:
            pass
        self.lock.release()
