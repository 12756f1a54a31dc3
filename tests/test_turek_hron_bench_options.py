"""The Turek-Hron benches' choice of the pressure solver (cases/turek_hron/sampling.py
``p_solver_table``): GAMG replaces the flap table's PCG in p and everything that inherits
from it, with the table's tolerances kept."""

from types import SimpleNamespace

from cases.turek_hron.bench_fsi3 import fluid_table
from fluid_openfoam import solver_settings


def fv(args):
    table = dict(fluid_table(args)["solvers"])
    p_default = {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-6, "relTol": 0.0}
    u_default = {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": 1e-10, "relTol": 0.0}
    return solver_settings.fv_solvers({"p": p_default, "U": u_default}, solver_settings.check(table))


def test_gamg_takes_p_pfinal_and_pcorr_with_the_flap_tables_tolerances():
    args = SimpleNamespace(level=2, boundary_layer=0, wake=0.4, flap_solvers=True, convection=None,
                           p_solver="GAMG", fluid_ranks=1, outer=2)
    out = fv(args)
    for name, rel in (("p", 1e-3), ("pcorr", 1e-3), ("pFinal", 0.0), ("pcorrFinal", 0.0)):
        d = out[name]
        assert (d["solver"], d["smoother"], d["tolerance"], d["relTol"]) == ("GAMG", "DIC", 1e-8, rel), name
        assert "preconditioner" not in d, name
    assert out["U"]["solver"] == "smoothSolver"          # the rest of the flap table unchanged


def test_without_the_option_the_flap_table_keeps_pcg():
    args = SimpleNamespace(level=2, boundary_layer=0, wake=0.4, flap_solvers=True, convection=None,
                           p_solver=None, fluid_ranks=1, outer=2)
    out = fv(args)
    assert (out["p"]["solver"], out["p"]["preconditioner"], out["p"]["relTol"]) == ("PCG", "DIC", 1e-3)
