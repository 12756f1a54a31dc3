"""The run command and its output directory (coupler/run_dir.py, coupler/interrupts.py,
coupler/timeouts.py): one run per directory, earlier runs kept unless --overwrite, checks before
anything is touched, exit codes, write failures, SIGTERM and the second Ctrl-C, interrupts
during set-up, timeouts handed to the participants. All on the 1-D tube (numpy)."""

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coupler.cli import main
from coupler.history import History, read
from coupler.observers import WatchPoint
from coupler.reference.tube1d import TubeFluid, TubeWall
from coupler.run_dir import _proc_stat
from coupler.timeouts import MIN_SOLVE_S, STARTUP_SOLVE_S
from test_coupler_resume import run_cli, tube_file

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'tests'}", "OPENBLAS_NUM_THREADS": "1"}
EVENTS: list = []   # what the recording participants below were told, in order


# -- participants used through import paths ("test_coupler_run_dir:<class>") ----------------------
class Recording:
    """Records set_timeouts, start and abort."""

    def set_timeouts(self, solve, connect):
        EVENTS.append((self.name, "timeouts", solve, connect))
        super().set_timeouts(solve, connect)

    def start(self):
        EVENTS.append((self.name, "start"))
        return super().start()

    def abort(self, reason):
        EVENTS.append((self.name, "abort"))
        super().abort(reason)


class RecordingFluid(Recording, TubeFluid):
    pass


class RecordingWall(Recording, TubeWall):
    pass


class InterruptedStart(Recording, TubeFluid):
    """Ctrl-C arrives while start() runs."""

    def start(self):
        EVENTS.append((self.name, "start"))
        raise KeyboardInterrupt


class HangingAbortWall(TubeWall):
    """abort() never returns; kill() leaves a mark in the run directory."""

    def abort(self, reason):
        time.sleep(60)

    def kill(self):
        (Path(self.run_dir) / "killed").write_text("killed\n")


def with_types(tmp_path, fluid: str, wall: str, run_keys: str = "") -> Path:
    return tube_file(tmp_path, run_keys=run_keys, replace={
        'type = "tube1d.fluid"': f'type = "test_coupler_run_dir:{fluid}"',
        'type = "tube1d.wall"': f'type = "test_coupler_run_dir:{wall}"'})


def write_lock(out: Path, pid, host=None, proc_start=None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    lock = {"pid": pid, "host": host or socket.gethostname(), "started": time.time() - 3600,
            "proc_start": proc_start, "command": "python -m coupler run other.toml"}
    (out / "run.lock").write_text(json.dumps(lock))
    return lock


def cli(*args, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "coupler", *map(str, args)], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def wait_for_line(proc: subprocess.Popen, text: str, limit_s: float = 60.0) -> None:
    t0 = time.monotonic()
    for line in proc.stdout:
        if text in line:
            return
        assert time.monotonic() - t0 < limit_s
    raise AssertionError(f"{text!r} never printed: {proc.stderr.read()}")


def lengths(history: dict) -> set:
    return {len(v) for v in history["windows"].values() if not isinstance(v, dict)}


# -- one run per directory --------------------------------------------------------------------------
def test_live_lock_stops_the_second_run_touching_nothing(tmp_path, capsys):
    holder = subprocess.Popen(["sleep", "30"])
    try:
        out = tmp_path / "run"
        lock = write_lock(out, holder.pid, proc_start=_proc_stat(holder.pid)[1])
        before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
        assert run_cli(tube_file(tmp_path), out) == 2
        err = capsys.readouterr().err
        assert f"in use by another run: pid {holder.pid} on {lock['host']} since " in err
        assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before
        assert json.loads((out / "run.lock").read_text()) == lock
    finally:
        holder.kill()
        holder.wait()


def test_second_run_while_the_first_runs(tmp_path, capsys):
    """The first run (a subprocess) holds the lock; the second stops naming it; the first
    finishes with a readable history of every window."""
    case, out = tube_file(tmp_path, end="10 ms"), tmp_path / "run"
    first = cli("run", case, "--output", out)
    try:
        wait_for_line(first, "window     1")
        assert run_cli(case, out) == 2
        assert f"in use by another run: pid {first.pid} " in capsys.readouterr().err
        stdout, stderr = first.communicate(timeout=120)
    finally:
        first.kill()
    assert first.returncode == 0, stderr
    h = read(out / "history.h5")
    assert lengths(h) == {100} and not h["warnings"].size
    assert not (out / "run.lock").exists()
    assert json.loads((out / "run.json").read_text())["status"] == "done"


def test_stale_locks_are_taken_over(tmp_path, capsys):
    """A dead pid, a zombie and a reused pid (a younger process under the same number)."""
    gone = subprocess.Popen(["true"])
    gone.wait()
    dead = gone.pid
    zombie = subprocess.Popen(["true"])
    while _proc_stat(zombie.pid)[0] != "Z":
        time.sleep(0.01)
    for i, (pid, start) in enumerate([(dead, None), (zombie.pid, None), (os.getpid(), 1)]):
        out = tmp_path / f"run{i}"
        write_lock(out, pid, proc_start=start)
        assert run_cli(tube_file(tmp_path, end="1 ms"), out) == 0
        assert f"taking over the stale lock of pid {pid} " in capsys.readouterr().err
        assert not (out / "run.lock").exists()
    zombie.wait()


def test_lock_of_another_host_is_held(tmp_path, capsys):
    out = tmp_path / "run"
    write_lock(out, 12345, host="elsewhere")
    assert run_cli(tube_file(tmp_path), out) == 2
    assert "pid 12345 on elsewhere since" in capsys.readouterr().err


# -- earlier runs and checks before anything is touched -------------------------------------------------
def test_earlier_run_is_kept_unless_overwrite(tmp_path, capsys):
    case, out = tube_file(tmp_path, end="2 ms"), tmp_path / "run"
    assert run_cli(case, out) == 0
    kept = (out / "history.h5").read_bytes()
    assert run_cli(case, out) == 2
    err = capsys.readouterr().err
    assert "holds an earlier run" in err and "--resume" in err and "--overwrite" in err
    assert (out / "history.h5").read_bytes() == kept
    longer = tube_file(tmp_path, end="3 ms")
    assert run_cli(longer, out, "--overwrite") == 0
    assert lengths(read(out / "history.h5")) == {30}
    assert sorted(p.name for p in (out / "restart" / "wall").iterdir()) == ["000010.npz", "000020.npz",
                                                                           "000030.npz"]


def test_unwritable_output_directory(tmp_path, capsys):
    (tmp_path / "file").write_text("not a directory")
    outs = [tmp_path / "file" / "out"] + ([Path("/proc/fsi-out")] if Path("/proc/self").exists() else [])
    for out in outs:
        case = tube_file(tmp_path, replace={'output_dir = "build/runs/tube1d"': f'output_dir = "{out}"'})
        assert main(["validate", str(case)]) == 2
        assert run_cli(case, out) == 2
        err = capsys.readouterr().err
        assert err.count(str(out)) == 2 and ("not a directory" in err or "not writable" in err)
        assert "Traceback" not in err


def test_validate_notes_an_earlier_run(tmp_path, capsys):
    out = tmp_path / "run"
    case = tube_file(tmp_path, end="1 ms", replace={'output_dir = "build/runs/tube1d"': f'output_dir = "{out}"'})
    assert main(["validate", str(case)]) == 0
    assert "note:" not in capsys.readouterr().out
    assert run_cli(case, out) == 0
    capsys.readouterr()
    assert main(["validate", str(case)]) == 0
    assert "holds an earlier run: `run` needs --resume (continue it) or --overwrite" in capsys.readouterr().out


@pytest.mark.parametrize("bad", ["end_time = nan", "end_time = inf", 'end_time = "-4 ms"'])
def test_bad_end_time_is_a_config_error_and_touches_nothing(tmp_path, capsys, bad):
    out = tmp_path / "run"
    assert run_cli(tube_file(tmp_path, end="1 ms"), out) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    case = tube_file(tmp_path, replace={'end_time = "4 ms"': bad})
    for argv in (["validate", str(case)], ["run", str(case), "--output", str(out), "--overwrite"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "run.end_time" in err and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


@pytest.mark.parametrize("value", ["nan", "-1.0", '"0 s"'])
def test_bad_timeouts_are_config_errors(tmp_path, capsys, value):
    case = tube_file(tmp_path, run_keys=f"solve_timeout = {value}\n")
    assert main(["validate", str(case)]) == 2
    assert "run.solve_timeout" in capsys.readouterr().err


# -- write failures -----------------------------------------------------------------------------------
def test_history_write_failure_names_file_and_window(tmp_path, monkeypatch, capsys):
    """A full disk in the middle of window 5's row: rc 4 naming history.h5 and window 5; the
    history keeps windows 1-4, every series the same length, and the reason."""
    append = History._append

    def failing(ds, value):
        if ds.name == "/windows/solves/wall" and ds.shape[0] == 4:
            raise OSError(errno.ENOSPC, "No space left on device")
        append(ds, value)

    monkeypatch.setattr(History, "_append", staticmethod(failing))
    out = tmp_path / "run"
    # history_flush = 0: every window is its own batch, so the failing one is window 5's
    assert run_cli(tube_file(tmp_path, run_keys="history_flush = 0\n"), out) == 4
    err = capsys.readouterr().err
    assert f"{out / 'history.h5'}: window 5: cannot write: No space left on device" in err
    h = read(out / "history.h5")
    assert lengths(h) == {4} and h["iterations"]["window"].max() == 4
    assert "aborted: OutputError" in h["warnings"][-1]


class FailingFile:
    """A file whose ``fail_at``-th write writes half its bytes, then fails (a full disk)."""

    def __init__(self, fh, fail_at: int):
        self.fh, self.fail_at, self.writes = fh, fail_at, 0

    def write(self, data: bytes):
        self.writes += 1
        if self.writes == self.fail_at:
            self.fh.write(data[: len(data) // 2])
            raise OSError(errno.ENOSPC, "No space left on device")
        return self.fh.write(data)

    def __getattr__(self, name):
        return getattr(self.fh, name)


def test_watch_write_failure_names_file_and_window(tmp_path, monkeypatch, capsys):
    init = WatchPoint.__init__

    def failing_init(self, *args, **kw):
        init(self, *args, **kw)
        self._fh = FailingFile(self._fh, fail_at=5)

    monkeypatch.setattr(WatchPoint, "__init__", failing_init)
    out = tmp_path / "run"
    assert run_cli(tube_file(tmp_path), out) == 4
    assert f"{out / 'watch_mid.csv'}: window 5: cannot write" in capsys.readouterr().err
    rows = (out / "watch_mid.csv").read_text().splitlines()
    assert rows[0] == "time,mid_x" and len(rows) == 5            # the header and windows 1-4, whole
    assert lengths(read(out / "history.h5")) == {5}              # the history is told first


# -- signals and set-up interrupts ---------------------------------------------------------------------------
def test_sigterm_is_an_interrupt(tmp_path):
    """SIGTERM: participants aborted, rc 143, the history readable up to the last accepted
    window with the reason, the lock released; the run then resumes to the end."""
    case, out = tube_file(tmp_path, end="10 ms"), tmp_path / "run"
    proc = cli("run", case, "--output", out)
    wait_for_line(proc, "window    30")
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 143, stderr
    assert "interrupted (SIGTERM)" in stderr and "--resume" in stderr
    h = read(out / "history.h5")
    n = lengths(h).pop()
    assert 30 <= n < 100 and "aborted: Interrupted: SIGTERM" in h["warnings"][-1]
    assert not (out / "run.lock").exists()
    assert json.loads((out / "run.json").read_text())["status"].startswith("interrupted (SIGTERM)")
    assert run_cli(case, out, "--resume") == 0
    assert lengths(read(out / "history.h5")) == {100}


def test_second_interrupt_kills_and_exits(tmp_path):
    """The first SIGINT starts the abort, which hangs in the wall; the second kills every
    participant (their kill hook) and exits at once with 130."""
    case, out = with_types(tmp_path, "RecordingFluid", "HangingAbortWall"), tmp_path / "run"
    proc = cli("run", case, "--output", out)
    wait_for_line(proc, "window    10")
    proc.send_signal(signal.SIGINT)
    time.sleep(1.0)
    assert proc.poll() is None                       # still in the wall's abort
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130 and time.monotonic() - t0 < 10
    assert "SIGINT again: killing the participants' processes" in stderr
    assert (out / "killed").read_text() == "killed\n"
    assert lengths(read(out / "history.h5")).pop() >= 10


def test_interrupt_during_start_aborts_every_participant(tmp_path, capsys):
    """Ctrl-C inside the fluid's start(): the fluid (its start interrupted) and the wall (never
    started) are both aborted; rc 130."""
    EVENTS.clear()
    assert run_cli(with_types(tmp_path, "InterruptedStart", "RecordingWall"), tmp_path / "run") == 130
    assert "interrupted (SIGINT)" in capsys.readouterr().err
    assert [e for e in EVENTS if e[1] != "timeouts"] == [("fluid", "start"), ("fluid", "abort"), ("wall", "abort")]


def test_setup_error_after_construction_aborts_every_participant(tmp_path):
    EVENTS.clear()
    case = with_types(tmp_path, "RecordingFluid", "RecordingWall",
                      run_keys='record = ["pressure"]\n')
    case.write_text(case.read_text().replace('name = "displacement"', 'name = "radius"')
                    .replace('data = "displacement"', 'data = "radius"'))
    assert run_cli(case, tmp_path / "run") == 2                  # the wall does not write 'radius'
    assert [e[1] for e in EVENTS if e[1] != "timeouts"] == ["abort", "abort"]


# -- timeouts --------------------------------------------------------------------------------------------
def test_timeouts_given_before_start_and_derived(tmp_path):
    """Without [run] solve_timeout: the start-up limit before start(), then after three
    windows max(60 s, 20 x the slowest iteration) (60 s here: a tube iteration takes ms)."""
    EVENTS.clear()
    assert run_cli(with_types(tmp_path, "RecordingFluid", "RecordingWall"), tmp_path / "a") == 0
    fluid = [e for e in EVENTS if e[0] == "fluid"]
    assert fluid[:3] == [("fluid", "timeouts", STARTUP_SOLVE_S, None), ("fluid", "start"),
                         ("fluid", "timeouts", MIN_SOLVE_S, None)]
    assert len(fluid) == 3
    EVENTS.clear()
    case = with_types(tmp_path, "RecordingFluid", "RecordingWall",
                      run_keys='solve_timeout = "5 s"\nconnect_timeout = "0.5 min"\n')
    assert run_cli(case, tmp_path / "b") == 0
    assert [e for e in EVENTS if e[1] == "timeouts"] == [("fluid", "timeouts", 5.0, 30.0),
                                                         ("wall", "timeouts", 5.0, 30.0)]
