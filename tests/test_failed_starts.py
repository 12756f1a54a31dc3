"""Every case-file error that can be seen before a run starts fails `validate` and `run` with the
key and the file named, and an earlier run's files in the output directory stay as they were
(byte for byte), even with --overwrite: the whole case is checked before anything is deleted,
regenerated or started. The cases are those of issue 17 on the flap's case file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FLAP = (ROOT / "cases" / "perpendicular_flap" / "case.toml").read_text()
LONG = "unix:/tmp/" + "x" * 120 + "/fluid.sock"

# (what is wrong, text replaced, its replacement, the key the error must name)
BAD = [
    ("negative convergence limit", "limit = 5e-4", "limit = -5e-4", "coupling.convergence[0].limit"),
    ("one wrong tag in a wet list", "wet = [1, 2, 4]", "wet = [1, 2, 7]", "participants.solid.wet[2]"),
    ("unknown generator parameter", "generator_params = { level = 1 }",
     "generator_params = { level = 1, levle = 2 }", "participants.fluid.generator_params.levle"),
    ("end time nan", "end_time = 5.0", "end_time = nan", "run.end_time"),
    ("negative window size", "dt = 0.01", "dt = -0.01", "run.dt"),
    ("a material number as a string", "1 = { E = 4e6,", '1 = { E = "4e6",', "participants.solid.materials.1.E"),
    ("a fluid time step of its own", "two_d = true", "two_d = true\ndt = 0.02", "participants.fluid.dt"),
    ("a TCP address open to other machines", "two_d = true", 'two_d = true\naddress = "tcp:0.0.0.0:5000"',
     "participants.fluid.address"),
    ("a socket path over the Unix limit", "two_d = true", f'two_d = true\naddress = "{LONG}"',
     "participants.fluid.address"),
]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "coupler", *args], capture_output=True, text=True, cwd=ROOT,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}, timeout=120)


def earlier_run(out: Path) -> dict[Path, bytes]:
    """Files that stand for an earlier run's results: its history and a fluid time folder."""
    files = {out / "history.h5": b"an earlier run's history", out / "fluid" / "0.5" / "U": b"its fluid field"}
    for f, data in files.items():
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(data)
    return files


def snapshot(out: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("what, old, new, key", BAD, ids=[b[0] for b in BAD])
def test_failed_start_names_the_key_and_touches_nothing(tmp_path, what, old, new, key):
    assert old in FLAP, f"the flap's case file no longer has {old!r}"
    case = tmp_path / "case.toml"
    case.write_text(FLAP.replace(old, new, 1))
    out = tmp_path / "out"
    earlier_run(out)
    before = snapshot(out)
    v = cli("validate", str(case))
    assert v.returncode == 2 and f"{case}: {key}" in v.stderr, (what, v.stderr)
    r = cli("run", str(case), "--output", str(out), "--overwrite")
    assert r.returncode == 2 and f"{case}: {key}" in r.stderr, (what, r.stderr)
    assert snapshot(out) == before, what      # nothing deleted, rewritten or added
