"""Coupled runs on several ranks (issue 18 item 5): the fluid on N ranks and the solid on M
ranks, each chosen in the case file, against the serial run of the same case.

The flap (cases/perpendicular_flap/case.toml, 5 windows) with the fluid on 2 ranks must give
the serial tip history to 1e-8 relative. The bound, from the method: a decomposition changes
(i) the order of the sums in every reduction (round-off, ~1e-16 relative per operation) and
(ii) the preconditioner, DIC / DILU being applied per subdomain, so the linear iterates differ
and only the converged solutions agree, to the solver tolerance. With the motion's diffusivity
uniform (a distance-weighted one inflates OpenFOAM's residual normalisation so that PCG stops
after one sweep at any tolerance, docs/decisions.md: serial and parallel then differ by the
unconverged ~13 % of the motion), every solve converged to an absolute 1e-14 and the coupling
to a relative 1e-10 per window, both runs are within ~1e-10 of the same discrete fixed point:
1e-8 leaves a factor 100 for the growth over 5 windows. Measured: 1e-14 (docs/results/fluid.md,
"Coupled on several ranks").
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from cases import bench_tools, runner
from coupler.schema import ConfigError
from fluid_openfoam.participant import ADAPTER_LIB

ROOT = Path(__file__).resolve().parent.parent
FLAP = ROOT / "cases" / "perpendicular_flap" / "case.toml"
WINDOWS = 5
TIGHT = {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-14, "rel_tol": 0.0}


def flap_overrides(fluid_ranks: int = 1, solid_ranks: int = 1) -> dict:
    """The flap with a uniform motion diffusivity, every linear solve to 1e-14 absolute and the
    coupling to 1e-10 relative, so that a decomposition cannot change the answer beyond
    round-off (module docstring)."""
    solvers = {"p": TIGHT, "cellDisplacement": dict(TIGHT, min_iter=1),
               "U": {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": 1e-14, "rel_tol": 0.0}}
    return {"run": {"write_interval": 100},
            "coupling": {"max_iterations": 60,
                         "convergence": [{"type": "relative", "data": "Displacement", "limit": 1e-10}]},
            "participants": {"fluid": {"n_procs": fluid_ranks, "generator_params": {"diffusivity": "uniform"},
                                       "solvers": runner.Replace(solvers)},
                             **({"solid": {"n_procs": solid_ranks}} if solid_ranks != 1 else {})}}


def run_flap(out: Path, fluid_ranks: int = 1, solid_ranks: int = 1) -> tuple[np.ndarray, list[int]]:
    """The tip's (x, y) displacement per window and the iterations per window."""
    shutil.rmtree(out, ignore_errors=True)
    case = bench_tools.scene(FLAP, out, flap_overrides(fluid_ranks, solid_ranks), end=0.01 * WINDOWS)
    result = runner.run(case)
    tip = runner.read_csv(out / "watch_tip.csv")
    return np.column_stack([tip["tip_x"], tip["tip_y"]]), result.iterations


@pytest.fixture(scope="module")
def serial_flap(tmp_path_factory):
    return run_flap(tmp_path_factory.mktemp("flap") / "serial")


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.openfoam
@pytest.mark.dolfinx
@pytest.mark.slow
def test_flap_fluid_on_two_ranks_gives_the_serial_tip_history(serial_flap, tmp_path):
    if not ADAPTER_LIB.exists():
        pytest.skip("adapter not built (make setup)")
    tip1, it1 = serial_flap
    out = tmp_path / "fluid2"
    tip2, it2 = run_flap(out, fluid_ranks=2)
    assert sorted(p.name for p in (out / "fluid").glob("processor*")) == ["processor0", "processor1"]
    assert "nProcs : 2" in (out / "fluid" / "log.pimpleFoam").read_text()
    assert len(tip1) == len(tip2) == WINDOWS
    assert np.abs(tip1).max() > 1e-3                  # the flap moved: the comparison means something
    assert it2 == it1
    assert relative(tip2, tip1) < 1e-8


def test_fluid_ranks_are_checked_in_the_case_file():
    for bad, said in ((0, "must be >= 1"), (1.5, "must be"), ("2", "must be"), (True, "must be")):
        with pytest.raises(ConfigError, match=r"participants\.fluid\.n_procs: " + said):
            bench_tools.scene(FLAP, "build/runs/unused", {"participants": {"fluid": {"n_procs": bad}}})
