"""The study command (coupler/study/) on the 1-D flexible tube (numpy, seconds): its table of
iterations against tolerance equals runs made directly through coupler.case, the scene equal to
the reference has error 0, an interrupted study runs only the missing scenes, and a bad key path
is a ConfigError naming it and the study file before anything runs."""

from __future__ import annotations

import csv
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from coupler import config as cfg
from coupler import study as studies
from coupler.case import build
from coupler.cli import main
from coupler.study import keypath, plot, results

ROOT = Path(__file__).resolve().parent.parent
TUBE = ROOT / "cases" / "tube1d" / "case.toml"
LIMITS = [1e-2, 1e-4, 1e-6, 1e-10]   # 1e-6 is the case file's own; 1e-10 the reference's

STUDY = """
title = "tube: iterations against tolerance"
case = "{case}"
output_dir = "{out}/runs"
results = "{out}/table"
quantities = ["watch:probe", "record:displacement", "history:residual/pressure"]
{extra}
[set]
"run.end_time" = "3 ms"
"run.watch" = [{{ name = "probe", data = "displacement", point = [0.01, 0.0, 0.0] }}]

[[vary]]
key = "{key}"
values = {values}

[reference]
"coupling.convergence[*].limit" = 1e-10
"""


def write_study(folder: Path, key="coupling.convergence[*].limit", values=LIMITS, extra="") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "study.toml"
    path.write_text(STUDY.format(case=TUBE, out=folder, key=key, values=json.dumps(values), extra=extra))
    return path


def direct_run(limit: float, out: Path) -> tuple[list[int], dict]:
    """The tube case run through coupler.case with the limit set by hand (not by the study):
    its iterations per window and solves per participant."""
    raw = tomllib.loads(TUBE.read_text())
    raw["run"].update(end_time="3 ms", output_dir=str(out), progress=False)
    for measure in raw["coupling"]["convergence"]:
        measure["limit"] = limit
    run = build(cfg.validate(raw, TUBE), history=False)
    run.execute()
    its = list(run.timing.iterations)
    counted = getattr(run.timing, "solves", None)   # solve calls per window, where the loop counts them
    return its, {p: sum(counted[p]) if counted else sum(its) for p in ("fluid", "wall")}


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """The study run with a limit of two scenes, then continued to its end."""
    folder = tmp_path_factory.mktemp("study")
    path = write_study(folder)
    first, second = [], []
    assert studies.run(studies.load(path), limit=2, echo=first.append) is None
    table = studies.run(studies.load(path), echo=second.append)
    return folder, table, first, second


def test_iterations_against_tolerance_equal_direct_runs(done, tmp_path):
    folder, table, _, _ = done
    rows = {r["label"]: r for r in table["rows"]}
    with open(folder / "table.csv", newline="") as fh:
        cells = {c["label"]: c for c in csv.DictReader(fh)}
    for limit in LIMITS:
        its, solves = direct_run(limit, tmp_path / f"{limit:g}")
        label = f"limit={limit:g}"
        expected = {"windows": len(its), "iterations_mean": float(np.mean(its)),
                    "iterations_max": int(max(its)), "solves": solves}
        assert {k: rows[label][k] for k in expected} == expected
        assert float(cells[label]["iterations_mean"]) == expected["iterations_mean"]
        assert int(cells[label]["iterations_max"]) == expected["iterations_max"]
        assert int(cells[label]["solves.fluid"]) == solves["fluid"]
    assert rows["limit=1e-06"]["same_as"] == "base"   # the case file's own limit: one run
    assert rows["limit=0.01"]["iterations_mean"] < rows["limit=1e-10"]["iterations_mean"]


def test_error_zero_for_the_reference_and_as_defined(done):
    folder, table, _, _ = done
    rows = {r["label"]: r for r in table["rows"]}
    assert rows["limit=1e-10"]["same_as"] == "reference"
    assert rows["limit=1e-10"]["errors"]["probe_x"] == {"max": 0.0, "rms": 0.0}
    assert rows["reference"]["errors"]["probe_x"] == {"max": 0.0, "rms": 0.0}
    for column in ("displacement", "residual/pressure"):   # a recorded field, a history series
        assert rows["limit=1e-10"]["errors"][column] == {"max": 0.0, "rms": 0.0}
        assert rows["limit=0.01"]["errors"][column]["max"] > 0
    ref = results.series(folder / "runs" / "reference", studies.spec.Quantity("watch:probe", "watch", "probe"))[1]["probe_x"]
    loose = results.series(rows["limit=0.01"]["run_dir"], studies.spec.Quantity("watch:probe", "watch", "probe"))[1]["probe_x"]
    d = np.abs(loose - ref)
    span = ref.max() - ref.min()
    assert rows["limit=0.01"]["errors"]["probe_x"] == {"max": d.max() / span, "rms": np.sqrt(np.mean(d**2)) / span}
    assert rows["limit=0.01"]["errors"]["probe_x"]["max"] > rows["base"]["errors"]["probe_x"]["max"] > 0
    assert table["reference_range"]["probe_x"] == span
    assert (folder / "table.png").is_file() and table["pareto"]


def test_resume_runs_only_the_missing_scenes(done):
    folder, _, first, second = done
    assert first[-1].startswith("stopped after 2 of 5 scenes")
    assert sum("ran in" in line for line in first) == 3          # the reference, base, limit=0.01
    assert all("not run again" in line for line in second[:3])
    assert "ran in" in second[3] and "limit=0.0001" in second[3]
    assert "the same case as 'base'" in second[4] and "the same case as 'reference'" in second[5]
    marker = folder / "runs" / "03-limit=0.0001" / "scene.json"
    marker.unlink()                                              # as if stopped inside scene 3
    again = []
    studies.run(studies.load(folder / "study.toml"), echo=again.append)
    assert [("ran in" in line) for line in again[:-1]] == [False, False, False, True, False, False]
    assert marker.is_file()


def test_bad_key_path_is_an_error_before_anything_runs(tmp_path):
    path = write_study(tmp_path, key="coupling.acceleration.reus", values=[4])
    with pytest.raises(cfg.ConfigError) as err:
        studies.load(path)
    assert str(path) in str(err.value) and "coupling.acceleration.reus" in str(err.value)
    assert "vary[0].values[0]" in str(err.value)
    assert main(["study", str(path)]) == 2
    assert not (tmp_path / "runs").exists()
    bad = write_study(tmp_path / "b", key="run.dt.value", values=[1])
    with pytest.raises(cfg.ConfigError, match=r"study.toml: vary\[0\].values\[0\]: key path 'run.dt.value': run.dt is"):
        studies.load(bad)
    product = write_study(tmp_path / "c", extra='combine = "product"')
    product.write_text(product.read_text().replace('["watch:probe",', '["watch:tip",'))
    with pytest.raises(cfg.ConfigError, match=r"quantities\[0\]: 'watch:tip': no \[\[run.watch\]\] point 'tip'"):
        studies.load(product)


def test_key_paths_and_override_tables():
    tree = {"coupling": {"convergence": [{"limit": 1}, {"limit": 2}], "acceleration": {"type": "x", "reuse": 8}}}
    ops = keypath.overrides({"coupling.convergence[*].limit": 5, "coupling": {"acceleration": {"reuse": 0}},
                             "coupling.predictor": {"type": "linear"}, "run.new.key": 1}, "set")
    out = keypath.apply(tree, ops, "s.toml")
    assert out["coupling"]["convergence"] == [{"limit": 5}, {"limit": 5}]
    assert out["coupling"]["acceleration"] == {"type": "x", "reuse": 0}       # walked into: merged
    assert out["coupling"]["predictor"] == {"type": "linear"} and out["run"] == {"new": {"key": 1}}
    assert tree["coupling"]["convergence"][0]["limit"] == 1                   # a copy
    with pytest.raises(cfg.ConfigError, match=r"s.toml: set: key path 'coupling.convergence\[2\].limit': "
                                              r"coupling.convergence has 2 element"):
        keypath.apply(tree, keypath.overrides({"coupling.convergence[2].limit": 1}, "set"), "s.toml")
    assert keypath.steps("a.b[0][*].c") == ["a", "b", 0, "*", "c"]
    assert keypath.short_name("coupling.convergence[*].limit") == "limit"


def test_interpolation_onto_the_reference_windows_and_pareto():
    t_ref = np.arange(1, 11) * 0.1
    t = np.arange(1, 21) * 0.05                          # half the window size
    ref = {"q": (t_ref, {"a": 3.0 * t_ref + 1.0})}
    errs, interpolated = results.errors(ref, {"q": (t, {"a": 3.0 * t + 1.0})})
    assert interpolated and errs["a"]["max"] < 1e-15
    errs, interpolated = results.errors(ref, {"q": (t_ref, {"a": 3.0 * t_ref + 1.0 + 0.27})})
    assert not interpolated and errs["a"]["max"] == pytest.approx(0.1) and errs["a"]["rms"] == pytest.approx(0.1)
    pts = [("a", 1.0, 1e-2), ("b", 2.0, 1e-3), ("c", 3.0, 1e-2), ("d", 0.5, 1e-1)]
    assert plot.pareto(pts) == ["d", "a", "b"]


def test_product_and_scene_tables_expand_as_documented(tmp_path):
    path = write_study(tmp_path, values=[1e-2, 1e-6], extra='combine = "product"')
    path.write_text(path.read_text() + """
[[vary]]
[[vary.scenes]]
label = "aitken"
"coupling.acceleration" = { type = "aitken", initial_relaxation = 0.02 }
[[vary.scenes]]
coupling.predictor = "constant"
""")
    st = studies.load(path)
    assert [s.label for s in st.scenes] == ["limit=0.01, aitken", "limit=0.01, vary1-2",
                                            "limit=1e-06, aitken", "limit=1e-06, vary1-2"]
    aitken = st.scenes[0].case.coupling.acceleration
    assert aitken.type == "aitken" and "reuse" not in aitken.params          # the table replaced
    assert st.scenes[3].case.coupling.predictor.type == "constant"
    assert st.scenes[3].case.coupling.acceleration.params["reuse"] == 8      # walked into: kept
    assert [m.params["limit"] for m in st.scenes[2].case.coupling.convergence] == [1e-6, 1e-6]
    assert st.scenes[0].case.run.output_dir == str(tmp_path / "runs" / "01-limit=0.01_aitken")
    assert main(["study", str(path), "--list"]) == 0 and not (tmp_path / "runs").exists()


def test_scene_folders_take_the_participants_own_folders(tmp_path):
    tree = {"run": {"output_dir": "x"}, "participants": {"fluid": {"work_dir": "build/runs/f"},
                                                          "solid": {"output": {"dir": "vtx", "stress": True}}}}
    out = studies.spec._redirected(tree, tmp_path / "01-base")
    assert out["run"]["output_dir"] == str(tmp_path / "01-base")
    assert out["participants"]["fluid"]["work_dir"] == str((tmp_path / "01-base" / "fluid").resolve())
    assert out["participants"]["solid"]["output"] == {"dir": str((tmp_path / "01-base" / "solid").resolve()),
                                                      "stress": True}
    assert tree["participants"]["fluid"]["work_dir"] == "build/runs/f"
