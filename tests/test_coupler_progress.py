"""The progress of ``python -m coupler run`` (coupler/cli.py, coupler/observers.py): a tqdm bar
when stdout is a terminal (a pseudo-terminal here, pty module), the per-window lines when it is
a pipe, nothing of either with --quiet. The 1-D tube, 20 windows (seconds)."""

import fcntl
import os
import pty
import re
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "tube1d" / "case.toml"
LINE = re.compile(rb"\[\s*(\d+)/20\] window\s+(\d+)\s+t = ")


def command(out: Path, *extra) -> list:
    return [sys.executable, "-m", "coupler", "run", str(CASE), "--output", str(out), "--windows", "20", *extra]


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def in_terminal(cmd: list, columns: int = 120) -> tuple[int, bytes]:
    """Run ``cmd`` with stdout and stderr on a pseudo-terminal of ``columns``; (rc, output)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, columns, 0, 0))
    proc = subprocess.Popen(cmd, stdout=slave, stderr=slave, stdin=subprocess.DEVNULL, env=env(), cwd=ROOT)
    os.close(slave)
    out = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:        # EIO: the child closed its end
            break
        if not chunk:
            break
        out += chunk
    os.close(master)
    return proc.wait(timeout=120), out


@pytest.mark.parametrize("columns", [120, 0])   # 0: a terminal that reports no size
def test_bar_in_a_terminal(tmp_path, columns):
    rc, out = in_terminal(command(tmp_path / "run"), columns)
    assert rc == 0, out.decode(errors="replace")
    assert not LINE.search(out)                          # no per-window line
    frames = out.split(b"\r")
    last = next(f for f in reversed(frames) if b" windows" in f and b"|" in f)
    assert b"100%" in last and b"20/20 windows" in last
    assert b"t = 0.002 s, it = " in last                 # simulated time, last window's iterations
    assert re.search(rb"\[\d\d:\d\d<00:00, +\d+\.\d\ds/window\]", last)   # elapsed < left, s/window
    assert b"done: 20 windows" in out


def test_lines_when_not_a_terminal(tmp_path):
    res = subprocess.run(command(tmp_path / "run"), capture_output=True, env=env(), cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr.decode()
    assert b"\r" not in res.stdout and b"s/window" not in res.stdout
    seen = [(int(a), int(b)) for a, b in LINE.findall(res.stdout)]
    assert seen == [(n, n) for n in range(1, 21)]        # one line per window, in order


def test_quiet_prints_neither(tmp_path):
    rc, out = in_terminal(command(tmp_path / "run", "--quiet"))
    assert rc == 0
    assert not LINE.search(out) and b"s/window" not in out and b"done: 20 windows" in out


def study_file(tmp_path: Path) -> Path:
    """A study of the tube (1 ms, 10 windows per scene), everything under tmp_path: the
    reference, the base case and two limits (4 runs)."""
    path = tmp_path / "study.toml"
    path.write_text(f'''case = "{CASE}"
output_dir = "{tmp_path / 'runs'}"
results = "{tmp_path / 'results'}"
quantities = ["watch:mid"]
[set]
"run.end_time" = "1 ms"
"run.watch" = [{{ name = "mid", data = "displacement", point = [0.025, 0.0, 0.0] }}]
[[vary]]
key = "coupling.convergence[*].limit"
values = [1e-3, 1e-5]
[reference]
"coupling.convergence[*].limit" = 1e-10
''')
    return path


def test_study_bar_in_a_terminal_and_lines_in_a_pipe(tmp_path):
    cmd = [sys.executable, "-m", "coupler", "study", str(study_file(tmp_path)), "--no-plot"]
    rc, out = in_terminal(cmd)
    assert rc == 0, out.decode(errors="replace")
    last = next(f for f in reversed(out.split(b"\r")) if b" scenes" in f and b"|" in f)
    assert b"100%" in last and b"4/4 scenes" in last and b"s/scene" in last
    assert out.count(b"[ref]") == 1 and b"[3/3]" in out          # the rows, printed above the bar
    res = subprocess.run(cmd, capture_output=True, env=env(), cwd=ROOT, timeout=120)   # done: found again
    assert res.returncode == 0, res.stderr.decode()
    assert b"\r" not in res.stdout and b"scenes [" not in res.stdout
    assert res.stdout.count(b"[ref]") == 1 and all(b"[%d/3]" % i in res.stdout for i in (1, 2, 3))


BENCH_SNIPPET = """
import sys
from cases import runner
case = runner.load(sys.argv[1], {{"run": {{"end_time": 0.002, "output_dir": sys.argv[2]}}}})
res = runner.run(case)
print("iterations", sum(res.iterations))
"""


@pytest.mark.parametrize("tty", [True, False])
def test_a_bench_run_shows_the_bar_only_in_a_terminal(tmp_path, tty):
    """cases/runner.py ``run`` (what every bench calls): the bar named by the output folder in a
    terminal, nothing of it in a pipe (a bench's log keeps its own lines)."""
    cmd = [sys.executable, "-c", BENCH_SNIPPET.format(), str(CASE), str(tmp_path / "bench_scene")]
    if tty:
        rc, out = in_terminal(cmd)
    else:
        res = subprocess.run(cmd, capture_output=True, env=env(), cwd=ROOT, timeout=120)
        rc, out = res.returncode, res.stdout
    assert rc == 0, out.decode(errors="replace")
    assert (b"bench_scene: " in out and b"20/20 windows" in out) is tty
    assert (b"\r" in out) is tty and b"iterations " in out
