"""The Turek-Hron load history of a resumed bench run (cases/turek_hron/sampling.py): the rows
computed after the resumed state are dropped, the ones before it kept byte for byte."""

from cases.turek_hron.sampling import keep_rows_until


def test_resume_keeps_the_rows_up_to_the_state_and_drops_the_later_ones(tmp_path):
    """Windows of 2e-3 s whose end times carry the round-off of a running sum (0.006 is written
    0.006000000000000001): the row at the state's time stays, the two after it go."""
    path = tmp_path / "loads.csv"
    rows = ["0.002,460.5,-1.25", "0.004,461.0,-2.5", "0.006000000000000001,461.5,-3.75",
            "0.008,462.0,-5.0", "0.01,462.5,-6.25"]
    path.write_text("time,drag,lift\n" + "\n".join(rows) + "\n")
    keep_rows_until(path, 0.006)
    assert path.read_text() == "time,drag,lift\n" + "\n".join(rows[:3]) + "\n"


def test_drag_and_lift_add_the_coupled_faces_and_every_monitor_total():
    """Drag and lift are the x and y sums of the flag's face forces (when the flag is coupled)
    and of every monitor patch's total (the cylinder; with a rigid flag, CFD3, the flag too).
    Integer-valued forces: the sums are exact."""
    from types import SimpleNamespace

    import numpy as np

    from cases.turek_hron.sampling import Loads

    def rows(monitors, data):
        fluid = SimpleNamespace(monitor_forces={k: np.array(v, float) for k, v in monitors.items()})
        loads = Loads(SimpleNamespace(participants={"fluid": fluid}))
        loads.window_accepted(SimpleNamespace(data=data), SimpleNamespace(t_end=0.25), None)
        return loads.rows

    faces = {"Force": SimpleNamespace(value=np.array([[1.0, -2.0, 0.0], [3.0, 5.0, 0.0]]))}
    assert rows({"cylinder": [10, 20, 0]}, faces) == [(0.25, 14.0, 23.0)]
    assert rows({"cylinder": [10, 20, 0], "flap": [4, -7, 0]}, {}) == [(0.25, 14.0, 13.0)]


def test_continued_cfd3_reads_the_total_force_per_metre_of_span(tmp_path):
    """cfd3_continue reads OpenFOAM v1912's forces function object (total, pressure and viscous
    vectors per line): drag and lift are the total's x and y over the mesh's depth, 0.01 m
    (numbers that divide exactly: the result is exact)."""
    import numpy as np

    from cases.turek_hron.cfd3_continue import read_forces

    d = tmp_path / "postProcessing" / "forces" / "16"
    d.mkdir(parents=True)
    (d / "force.dat").write_text(
        "# Force\n# CofR : (0 0 0)\n#\n# Time\t(total_x total_y total_z)\t(pressure_x pressure_y pressure_z)\t"
        "(viscous_x viscous_y viscous_z)\n"
        "16.002\t(4.5 -1.25 1e-18)\t(4 -1 0)\t(0.5 -0.25 0)\n16.004\t(4.25 2.5 0)\t(4 2 0)\t(0.25 0.5 0)\n")
    np.testing.assert_array_equal(read_forces(tmp_path), [[16.002, 450.0, -125.0], [16.004, 425.0, 250.0]])


def test_continued_cfd3_names_a_missing_start_time_before_writing(tmp_path):
    """A --time the source does not have is refused with the directory named and the times it
    has listed, before the new case is written."""
    import pytest

    from cases.turek_hron.cfd3_continue import source_time

    (tmp_path / "constant" / "polyMesh").mkdir(parents=True)
    for t in ("0", "2", "4"):
        (tmp_path / t).mkdir()
        (tmp_path / t / "U").write_text("")
    assert source_time(tmp_path, None) == "4"
    with pytest.raises(SystemExit, match=r"--time 3: .*3 has no U \(times: 2, 4\)"):
        source_time(tmp_path, "3")
