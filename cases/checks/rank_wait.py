"""How the wall's ranks wait for the coupler's next command (solid_fenicsx/rank_worker.py,
``IDLE_S``): the CPU a waiting rank burns and the delay before it sees the command, for a
blocking MPI broadcast (MPICH busy-polls), for probing with a sleep of 0.1, 0.5 and 2 ms, and
for probing with a sleep that doubles from 10 us up to 0.5 ms (``backoff``), after a long gap
(1 s: the fluid solving) and a short one (2 ms: a command right after the last).
Writes build/bench/rank_wait.json and prints a table.

Two ranks of the venv's MPICH under ``mpiexec.gforker``; rank 0 sleeps the gap, then passes a
command; rank 1 reports its CPU seconds over
the wait (``time.process_time``) and the delay from the send to its receipt (both ranks on
one machine: ``time.time`` is one clock), the median of ``REPEATS``.

    python -m cases.checks.rank_wait          (part of make bench-scaling)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from cases import runner

REPEATS = 5
MODES = ["bcast", "probe:1e-4", "probe:5e-4", "probe:2e-3", "backoff:5e-4"]
GAPS = {"long": 1.0, "short": 2e-3}    # s rank 0 is busy before the command: a fluid solve, a hop

RANKS = r"""
import json, sys, time
import numpy as np
from solid_fenicsx.mpi import MPI
c = MPI.COMM_WORLD
mode, wait, repeats = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
cpu, delay = [], []
for _ in range(repeats):
    c.Barrier()
    t_cpu = time.process_time()
    if c.rank == 0:
        time.sleep(wait)
        sent = time.time()
        c.bcast(sent, root=0) if mode == "bcast" else c.send(sent, dest=1, tag=77)
    elif mode == "bcast":
        sent = c.bcast(None, root=0)
    else:
        kind, top = mode.split(":")
        idle = 1e-5 if kind == "backoff" else float(top)
        while not c.iprobe(source=0, tag=77):
            time.sleep(idle)
            if kind == "backoff":
                idle = min(2.0 * idle, float(top))
        sent = c.recv(source=0, tag=77)
    if c.rank == 1:
        delay.append(time.time() - sent)
        cpu.append(time.process_time() - t_cpu)
if c.rank == 1:
    print(json.dumps({"cpu_s": float(np.median(cpu)), "delay_ms": 1e3 * float(np.median(delay))}))
"""


def measure(mode: str, gap: str) -> dict:
    venv = Path(sys.prefix) / "bin"
    out = subprocess.run([str(venv / "mpiexec.gforker"), "-n", "2", sys.executable, "-c", RANKS, mode,
                          str(GAPS[gap]), str(REPEATS)], capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, PYTHONPATH=str(runner.ROOT)))
    if out.returncode != 0:
        raise RuntimeError(f"{mode}: {out.stderr[-2000:]}")
    return {"mode": mode, "wait_s": GAPS[gap], **json.loads(out.stdout.splitlines()[-1]), "load": os.getloadavg()[0]}


def main() -> dict:
    rows = [measure(m, gap) for gap in GAPS for m in MODES]
    runner.print_table(rows, ["mode", "wait_s", "cpu_s", "delay_ms", "load"])
    data = {"repeats": REPEATS, "note": "a shared machine: load average beside each row", "rows": rows}
    print(f"wrote {runner.write_json('rank_wait', data)}")
    return data


if __name__ == "__main__":
    main()
