"""Start and stop the solver process so that no exit of the coupler leaves it running.

A solver is started
- in a session of its own (``start_new_session``): :func:`kill` ends its whole process group
  and every process below it (mpirun puts each rank into a group of its own), and a Ctrl-C in
  the terminal reaches only the coupler, which decides what the solver does;
- with ``PR_SET_PDEATHSIG = SIGKILL`` (prctl(2), set between fork and exec): the kernel kills
  it when the coupler's process dies, even by SIGKILL, when no Python code runs any more. The
  signal follows the death of the *thread* that started it: start solvers from the main thread;
- in a registry that an ``atexit`` handler empties (every normal or error exit of Python).

:func:`describe_exit` words a return code as a person reads it (exit code or signal name).
"""

from __future__ import annotations

import atexit
import ctypes
import os
import signal
import subprocess
from pathlib import Path

PR_SET_PDEATHSIG = 1
_LIBC = ctypes.CDLL(None, use_errno=True)
_LIVE: set[subprocess.Popen] = set()


def _die_with(parent: int):
    """The child's pre-exec hook: SIGKILL when ``parent`` dies (and at once if it already has)."""
    def hook() -> None:
        _LIBC.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:     # the parent died before prctl took effect
            os._exit(1)
    return hook


def spawn(cmd: list[str], log_path: Path, cwd: Path, env: dict[str, str]) -> subprocess.Popen:
    """Start ``cmd`` with stdout and stderr to ``log_path`` (see the module docstring)."""
    with open(log_path, "w") as logf:
        proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, env=env, cwd=cwd,
                                start_new_session=True, preexec_fn=_die_with(os.getpid()))
    _LIVE.add(proc)
    return proc


def kill(proc: subprocess.Popen | None, wait_s: float = 1.0) -> None:
    """SIGKILL the process group of ``proc`` (a stopped process too, and ranks left behind by
    an mpirun that already ended) and reap it (waiting at most ``wait_s``: SIGKILL cannot be
    ignored, so this is only the kernel's delivery)."""
    if proc is None or proc not in _LIVE:
        return
    ranks = descendants(proc.pid)      # mpirun puts each rank in a process group of its own
    for pid, group in [(proc.pid, True)] + [(r, False) for r in ranks]:
        try:
            os.killpg(pid, signal.SIGKILL) if group else os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    try:
        proc.wait(timeout=wait_s)
    except subprocess.TimeoutExpired:
        return                          # not reaped: the atexit handler tries again
    forget(proc)


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (children, their children, ...), from /proc."""
    out, todo = [], [pid]
    while todo:
        for task in Path(f"/proc/{todo.pop()}/task").glob("*/children"):
            try:
                kids = [int(k) for k in task.read_text().split()]
            except OSError:
                continue
            out += kids
            todo += kids
    return out


def forget(proc: subprocess.Popen) -> None:
    """``proc`` ended on its own (reaped by the caller): nothing left to kill at exit."""
    _LIVE.discard(proc)


def describe_exit(returncode: int | None) -> str:
    """'exit code 1', 'killed by signal SIGKILL', or 'still running'."""
    if returncode is None:
        return "still running"
    if returncode < 0:
        try:
            return f"killed by signal {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exit code {returncode}"


@atexit.register
def _kill_all() -> None:
    for proc in list(_LIVE):
        kill(proc)
