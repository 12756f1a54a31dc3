"""Resume (coupler/resume.py): a run of the 1-D tube stopped after N windows and continued with
``--resume`` equals the uninterrupted run exactly: every history series but the timings, the
watch point's CSV, the recorded data, and the final state (the coupler's data, past values and
accelerator, the participants' restart files). Exactly, not within a tolerance: the resumed
windows start from the same numbers (the accepted state of both participants, the coupled data
with their predictor history, the accelerator's reused columns as built), and the reference
participants' solves are deterministic functions of them."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from coupler.cli import main
from coupler.history import read
from coupler.participant import Participant, ParticipantError
from coupler.reference.tube1d import TubeWall
from coupler.resume import read_tree

ROOT = Path(__file__).resolve().parents[1]
TIMINGS = {"wall_time", "coupler_time", "mapping_time", "acceleration_time", "participant_time"}
WATCH = ('watch = [{ name = "mid", data = "displacement", point = [0.025, 0.0, 0.0] }]\n'
         'record = ["pressure"]\n')


def tube_file(tmp_path: Path, end: str = "4 ms", acceleration: str | None = None, run_keys: str = WATCH,
              replace: dict | None = None) -> Path:
    """The tube1d case file with ``end_time``, extra [run] keys, another acceleration table
    and plain text replacements; written to ``tmp_path``/case.toml."""
    text = (ROOT / "cases" / "tube1d" / "case.toml").read_text()
    text = text.replace('end_time = "10 ms"', f'end_time = "{end}"')
    text = text.replace("write_interval = 10\n", "write_interval = 10\n" + run_keys)
    if acceleration is not None:
        head, rest = text.split("[coupling.acceleration]")
        text = head + "[coupling.acceleration]\n" + acceleration + "\n\n" + rest[rest.index("[participants.fluid]"):]
    for old, new in (replace or {}).items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


def run_cli(case: Path, out: Path, *extra) -> int:
    return main(["run", str(case), "--output", str(out), "--quiet", *extra])


def assert_same_series(a: dict, b: dict, where: str = "") -> None:
    """Every dataset of two history trees equal exactly (NaN = NaN), the timings left out."""
    assert set(a) == set(b), where
    for key in a:
        if key == "attrs" or key in TIMINGS:
            continue
        if isinstance(a[key], dict):
            assert_same_series(a[key], b[key], f"{where}/{key}")
        elif a[key].dtype.kind == "f":
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{where}/{key}")
        else:
            assert list(a[key]) == list(b[key]), f"{where}/{key}"


def assert_same_tree(a, b, where: str = "") -> None:
    if isinstance(a, dict):
        assert set(a) == set(b), where
        for key in a:
            assert_same_tree(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_tree(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
    else:
        assert a == b, where


def assert_same_run(ref: Path, other: Path, windows: int = 40) -> None:
    """Histories, watch point, recorded data and final states of two runs identical."""
    h_ref, h = read(ref / "history.h5"), read(other / "history.h5")
    assert len(h["windows"]["index"]) == windows
    assert_same_series(h_ref, h)
    assert (ref / "watch_mid.csv").read_bytes() == (other / "watch_mid.csv").read_bytes()
    with h5py.File(ref / "data.h5") as f, h5py.File(other / "data.h5") as g:
        for name in ("time", "pressure"):
            np.testing.assert_array_equal(f[name][()], g[name][()])
    a, b = read_tree(ref / "coupler_state.npz"), read_tree(other / "coupler_state.npz")
    assert a["index"] == windows
    assert_same_tree(a, b)
    for name in ("fluid", "wall"):
        f = f"restart/{name}/{windows:06d}.npz"
        assert_same_tree(read_tree(ref / f), read_tree(other / f))


ACCELERATIONS = {
    "iqn-ils": None,
    "iqn-ils-gram": 'type = "iqn-ils"\ninitial_relaxation = 0.02\nreuse = 8\nsolver = "gram"',
    "aitken": 'type = "aitken"\ninitial_relaxation = 0.02',
    "iqn-imvj": 'type = "iqn-imvj"\ninitial_relaxation = 0.02',
}


@pytest.mark.parametrize("acc", list(ACCELERATIONS))
def test_resume_after_windows_equals_uninterrupted(tmp_path, acc):
    """--windows 25 (its last window is a write window), then --resume to 40."""
    case = tube_file(tmp_path, acceleration=ACCELERATIONS[acc])
    assert run_cli(case, tmp_path / "ref") == 0
    assert run_cli(case, tmp_path / "cut", "--windows", "25") == 0
    assert read_tree(tmp_path / "cut" / "coupler_state.npz")["index"] == 25
    assert run_cli(case, tmp_path / "cut", "--resume") == 0
    assert_same_run(tmp_path / "ref", tmp_path / "cut")
    assert read(tmp_path / "cut" / "history.h5")["attrs"]["resumed"] == "25"


def test_resume_parallel_quadratic_equals_uninterrupted(tmp_path):
    """Parallel-implicit (both fields iterated, value scaling carried over) with the
    quadratic predictor (three past values per field)."""
    case = tube_file(tmp_path, replace={'scheme = "serial-implicit"': 'scheme = "parallel-implicit"',
                                        'predictor = "linear"': 'predictor = "quadratic"'})
    assert run_cli(case, tmp_path / "ref") == 0
    assert run_cli(case, tmp_path / "cut", "--windows", "17") == 0
    assert run_cli(case, tmp_path / "cut", "--resume") == 0
    assert_same_run(tmp_path / "ref", tmp_path / "cut")


def test_interrupt_inside_a_window_then_resume(tmp_path, monkeypatch, capsys):
    """Ctrl-C inside the wall's solve of window 25: rc 130, the history holds windows 1-24
    (every series the same length) and the abort; the state is window 20's. The resumed run
    cuts windows 21-24 and the abort off and equals the uninterrupted run."""
    case = tube_file(tmp_path)
    assert run_cli(case, tmp_path / "ref") == 0
    solve = TubeWall.solve

    def interrupted(self, window, inputs):
        if window.index == 25:
            raise KeyboardInterrupt
        return solve(self, window, inputs)

    with monkeypatch.context() as m:
        m.setattr(TubeWall, "solve", interrupted)
        assert run_cli(case, tmp_path / "cut") == 130
    err = capsys.readouterr().err
    assert "interrupted (SIGINT)" in err and "--resume" in err
    h = read(tmp_path / "cut" / "history.h5")
    assert {len(v) for k, v in h["windows"].items() if not isinstance(v, dict)} == {24}
    assert any("window 25: aborted: KeyboardInterrupt" in w for w in h["warnings"])
    assert read_tree(tmp_path / "cut" / "coupler_state.npz")["index"] == 20
    assert not (tmp_path / "cut" / "run.lock").exists()
    assert run_cli(case, tmp_path / "cut", "--resume") == 0
    assert_same_run(tmp_path / "ref", tmp_path / "cut")
    assert read(tmp_path / "cut" / "history.h5")["attrs"]["resumed"] == "20"


def test_resume_refusals_touch_nothing(tmp_path, capsys):
    """Nothing to resume, a finished run, a changed dt: rc 2 with the reason; the run's files
    are unchanged."""
    case = tube_file(tmp_path)
    assert run_cli(case, tmp_path / "empty", "--resume") == 2
    assert "nothing to resume" in capsys.readouterr().err
    out = tmp_path / "run"
    assert run_cli(case, out) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != "run.json"}
    assert run_cli(case, out, "--resume") == 2
    assert "raise run.end_time or run.windows" in capsys.readouterr().err
    other_dt = tube_file(tmp_path, end="8 ms", replace={'dt = "0.1 ms"': 'dt = "0.2 ms"'})
    assert run_cli(other_dt, out, "--resume") == 2
    assert "run.dt" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != "run.json"} == before


def test_resume_extends_a_finished_run(tmp_path):
    """A longer end_time continues a finished run: 4 ms, then resumed to 6 ms, equals 6 ms."""
    assert run_cli(tube_file(tmp_path, end="6 ms"), tmp_path / "ref") == 0
    assert run_cli(tube_file(tmp_path, end="4 ms"), tmp_path / "cut") == 0
    assert run_cli(tube_file(tmp_path, end="6 ms"), tmp_path / "cut", "--resume") == 0
    h_ref, h = read(tmp_path / "ref" / "history.h5"), read(tmp_path / "cut" / "history.h5")
    assert_same_series(h_ref, h)


def test_watch_file_replaced_by_a_directory_on_resume(tmp_path, capsys):
    """The watch point's CSV path is a directory when the run resumes: rc 4 naming the file."""
    case = tube_file(tmp_path)
    out = tmp_path / "run"
    assert run_cli(case, out, "--windows", "20") == 0
    (out / "watch_mid.csv").unlink()
    (out / "watch_mid.csv").mkdir()
    assert run_cli(case, out, "--resume") == 4
    err = capsys.readouterr().err
    assert "watch_mid.csv" in err and "before the first window" in err
    assert len(read(out / "history.h5")["windows"]["index"]) == 20


def test_participant_without_resume_says_so():
    class Plain(Participant):
        def start(self):
            return {}

    p = Plain()
    p.name = "solid"
    with pytest.raises(ParticipantError, match="'solid' \\(Plain\\) cannot resume"):
        p.resume_at(0.01, 10)
    p.kill()   # the default kill hook does nothing and does not fail


def test_resume_needs_the_history_it_continues(tmp_path, capsys):
    case, out = tube_file(tmp_path), tmp_path / "run"
    assert run_cli(case, out, "--windows", "20", "--no-history") == 0
    assert run_cli(case, out, "--resume") == 2
    assert "history.h5: missing" in capsys.readouterr().err
    assert run_cli(case, out, "--resume", "--no-history") == 0
    assert read_tree(out / "coupler_state.npz")["index"] == 40
