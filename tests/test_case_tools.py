"""What the case scripts share (cases/bench_tools.py) and the renamed options of the valve bench:
a scene is its case file moved to its own directory with its overrides merged in order, and an
old option value is an error that names the new one. No solver runs."""

from __future__ import annotations

import pytest

from cases import bench_tools, runner

FLAP = runner.ROOT / "cases" / "perpendicular_flap" / "case.toml"


def test_scene_moves_the_run_and_merges_overrides_in_order(tmp_path):
    out = tmp_path / "flap"
    case = bench_tools.scene(FLAP, out, {"coupling": {"max_iterations": 7}},
                             {"coupling": {"max_iterations": 9, "lead": None}}, end=0.05, dt=0.005)
    assert case.run.output_dir == str(out) and case.run.dt == 0.005 and case.run.windows == 10
    assert case.participants["fluid"].params["work_dir"] == f"{out}/fluid"
    assert case.coupling.max_iterations == 9                      # the last override wins
    assert runner.load(FLAP).coupling.lead and not case.coupling.lead   # None deletes the file's key


def test_scene_replace_table(tmp_path):
    accel = {"type": "aitken", "initial_relaxation": 0.3}
    case = bench_tools.scene(FLAP, tmp_path, {"coupling": {"acceleration": runner.Replace(accel)}})
    assert case.coupling.acceleration.type == "aitken"
    assert case.run.windows == runner.load(FLAP).run.windows      # not given: the file's end and dt


@pytest.mark.parametrize("option, old, new", [("--level", "seed", "paper_size"),
                                              ("--pressure", "seed", "three_lobe"),
                                              ("--pressure", "seed_rc", "three_lobe_fitted")])
def test_valve_bench_old_option_values_name_the_new(option, old, new, capsys):
    from cases.valve_3d import plan

    with pytest.raises(SystemExit):
        plan.parser("valve").parse_args([option, old])
    assert f"'{old}' is now called '{new}'" in capsys.readouterr().err
    args = plan.parser("valve").parse_args([option, new])
    assert getattr(args, option[2:]) == new


def test_valve_bench_defaults_are_the_renamed_values():
    from cases.valve_3d import params as P
    from cases.valve_3d import plan

    args = plan.parser("valve").parse_args([])
    assert args.level == "paper_size" and args.pressure == "three_lobe_fitted"
    assert set(P.LEVELS) == {"paper_size", "fine"}
    assert set(P.PRESSURES) == set(P.PRESSURE_TEXT) == {"sine", "three_lobe", "three_lobe_fitted"}
