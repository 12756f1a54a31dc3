"""The fluid's solver settings in the case file ([participants.fluid.solvers.<field>] and
[participants.fluid.pimple], fluid_openfoam/solver_settings.py): every error names the key and
the file; a given setting reaches the generated system/fvSolution; nothing given leaves the
generator's fvSolution as it was. No solver runs."""

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from coupler import config as cfg
from fluid_openfoam import case_setup
from fluid_openfoam.participant import OpenFOAMParticipant

ROOT = Path(__file__).resolve().parents[1]
_CASE = (ROOT / "cases" / "perpendicular_flap" / "case.toml").read_text()
# the flap's case file without its own solvers and pimple tables: each test adds its own
FLAP = _CASE[:_CASE.index("[participants.fluid.solvers]")] + _CASE[_CASE.index("[participants.solid]"):]
TUTORIAL_LIKE = """
[participants.fluid.solvers]
U = { solver = "smoothSolver", smoother = "symGaussSeidel", tolerance = 1e-6, rel_tol = 1e-4 }
UFinal = { rel_tol = 0.0 }
[participants.fluid.solvers.p]
solver = "PCG"
preconditioner = "DIC"
tolerance = 1e-8
rel_tol = 1e-3
[participants.fluid.solvers.pFinal]
rel_tol = 0.0
[participants.fluid.solvers.cellDisplacement]
solver = "smoothSolver"
tolerance = 1e-6
rel_tol = 1e-4
min_iter = 2
[participants.fluid.pimple]
consistent = true
n_correctors = 3
"""


def write(tmp_path: Path, extra: str) -> Path:
    p = tmp_path / "case.toml"
    p.write_text(FLAP + extra)
    return p


def error_of(tmp_path: Path, extra: str) -> str:
    with pytest.raises(cfg.ConfigError) as exc:
        cfg.load(write(tmp_path, extra))
    return str(exc.value)


def parse_foam(text: str) -> dict:
    """A written OpenFOAM dictionary as nested dicts of strings (after the FoamFile header)."""
    tokens = re.findall(r"[{};]|[^\s{};]+", text[text.index("}") + 1:])
    out, stack, words = {}, [], []
    for tok in tokens:
        if tok == "{":
            stack.append(out)
            out[words[0]] = {}
            out, words = out[words[0]], []
        elif tok == "}":
            out = stack.pop()
        elif tok == ";":
            out[words[0]] = " ".join(words[1:])
            words = []
        else:
            words.append(tok)
    return out


def generated_fv_solution(tmp_path: Path, extra: str) -> dict:
    """fvSolution as the flap's generator writes it from the case file (blockMesh runs)."""
    c = cfg.load(write(tmp_path, extra))
    fluid = OpenFOAMParticipant.from_config("fluid", c.participants["fluid"].params, tmp_path)
    fluid._generate()
    return parse_foam((fluid.case_dir / "system" / "fvSolution").read_text())


def test_unknown_key_in_a_solver_table_names_it_and_the_file(tmp_path):
    msg = error_of(tmp_path, "[participants.fluid.solvers.p]\nrelax = 0.3\n")
    assert str(tmp_path / "case.toml") in msg, msg
    assert ": participants.fluid.solvers.p.relax: unknown key in [participants.fluid.solvers.p]" in msg, msg
    assert "rel_tol" in msg and "min_iter" in msg, msg            # the known keys are listed
    msg = error_of(tmp_path, "[participants.fluid.solvers.Ux]\ntolerance = 1e-6\n")
    assert ": participants.fluid.solvers.Ux: unknown key" in msg and "cellDisplacementFinal" in msg, msg
    msg = error_of(tmp_path, "[participants.fluid.pimple]\nn_correctors = 3\nmomentum_predictor = false\n")
    assert ": participants.fluid.pimple.momentum_predictor: unknown key" in msg, msg


def test_openfoam_spelling_names_the_case_file_key(tmp_path):
    msg = error_of(tmp_path, "[participants.fluid.solvers.pFinal]\nrelTol = 0.0\n")
    assert ": participants.fluid.solvers.pFinal.relTol: renamed: give it as rel_tol" in msg, msg
    msg = error_of(tmp_path, "[participants.fluid.pimple]\nnCorrectors = 2\n")
    assert ": participants.fluid.pimple.nCorrectors: renamed: give it as n_correctors" in msg, msg


@pytest.mark.parametrize("extra, expect", [
    ('[participants.fluid.solvers.p]\ntolerance = "small"\n', "solvers.p.tolerance: must be a number"),
    ("[participants.fluid.solvers.p]\nrel_tol = 2.0\n", "solvers.p.rel_tol: must be <= 1.0"),
    ("[participants.fluid.solvers.U]\nmin_iter = -1\n", "solvers.U.min_iter: must be >= 0"),
    ("[participants.fluid.solvers.U]\nmin_iter = 2.5\n", "solvers.U.min_iter: must be an integer"),
    ('[participants.fluid.solvers.U]\nsolver = "PCG"\n', "solvers.U.solver: 'PCG' is not one of: PBiCG,"),
    ('[participants.fluid.solvers.p]\nsolver = "smoothSolver"\nsmoother = "DILU"\n',
     "solvers.p.smoother: 'DILU' is not one of"),
    ('[participants.fluid.solvers.p]\nsolver = "smoothSolver"\npreconditioner = "DIC"\n',
     "solvers.p.preconditioner: goes with solver = PCG | PBiCG | PBiCGStab"),
    ('[participants.fluid.solvers.p]\nsmoother = "DIC"\n', "solvers.p.smoother: goes with solver = smoothSolver"),
    ("[participants.fluid.solvers.cellDisplacement]\nmin_iter = 20\nmax_iter = 10\n",
     "solvers.cellDisplacement.min_iter: must be <= max_iter (10)"),
    ("[participants.fluid.pimple]\nn_correctors = 0\n", "pimple.n_correctors: must be >= 1"),
    ('[participants.fluid.pimple]\nconsistent = "yes"\n', "pimple.consistent: must be a boolean"),
])
def test_bad_values_are_errors_naming_the_key(tmp_path, extra, expect):
    msg = error_of(tmp_path, extra)
    assert f"case.toml: participants.fluid.{expect}" in msg, msg


@pytest.mark.parametrize("param, table", [("n_correctors", "pimple.n_correctors"),
                                          ("p_tolerance", "solvers.p.tolerance"),
                                          ("motion_tolerance", "solvers.cellDisplacement.tolerance")])
def test_generator_params_point_to_the_solver_tables(tmp_path, param, table):
    p = tmp_path / "case.toml"
    p.write_text(FLAP.replace("{ level = 1 }", f"{{ level = 1, {param} = 3 }}"))
    with pytest.raises(cfg.ConfigError) as exc:
        cfg.load(p)
    assert f"generator_params.{param}: renamed: give it as participants.<name>.{table}" in str(exc.value)


def test_motion_settings_need_a_moving_mesh(tmp_path):
    text = FLAP.replace("two_d = true", "two_d = true\nmoving = false")
    p = tmp_path / "static.toml"
    p.write_text(text + "[participants.fluid.solvers.cellDisplacement]\nmin_iter = 2\n")
    with pytest.raises(cfg.ConfigError, match=r"static.toml: participants.fluid.solvers.cellDisplacement: "
                                              r"the mesh does not move"):
        cfg.load(p)


def test_settings_reach_fv_solution_with_inheritance():
    case = case_setup.FluidCase(patches={"w": "coupled"}, nu=1.0, rho=1.0, dt=0.01, end_time=1.0,
                                motion={"solver": "displacementLaplacian"}, p_solver="GAMG",
                                solvers={"p": {"solver": "PCG", "rel_tol": 1e-3}, "pFinal": {"rel_tol": 0.0},
                                         "UFinal": {"solver": "smoothSolver", "tolerance": 1e-6},
                                         "cellDisplacement": {"min_iter": 2}})
    s = case_setup.fv_solvers(case)
    assert s["p"] == {"solver": "PCG", "tolerance": 1e-8, "relTol": 1e-3, "preconditioner": "DIC"}
    assert s["pcorr"] == s["p"] and s["pFinal"] == {**s["p"], "relTol": 0.0} and s["pcorrFinal"] == s["pFinal"]
    assert s["U"] == {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": 1e-9, "relTol": 0.0}
    assert s["UFinal"] == {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-6, "relTol": 0.0}
    assert s["cellDisplacementFinal"]["minIter"] == 2 and s["cellDisplacementFinal"]["solver"] == "PCG"
    assert "cacheAgglomeration" not in s["p"]                      # GAMG's key went with GAMG


def test_programmatic_settings_are_checked_too():
    with pytest.raises(cfg.ConfigError, match=r"FluidCase: solvers.p.reltol: unknown key"):
        case_setup.FluidCase(patches={}, nu=1.0, rho=1.0, dt=0.01, end_time=1.0, solvers={"p": {"reltol": 0.1}})


needs_foam = pytest.mark.skipif(shutil.which("blockMesh") is None, reason="OpenFOAM (blockMesh) not installed")


@needs_foam
def test_case_file_settings_reach_the_generated_fv_solution(tmp_path):
    fv = generated_fv_solution(tmp_path, TUTORIAL_LIKE)
    s, pimple = fv["solvers"], fv["PIMPLE"]
    assert s["p"] == {"solver": "PCG", "preconditioner": "DIC", "tolerance": "1e-08", "relTol": "0.001"}
    assert s["pFinal"]["relTol"] == "0.0" and s["pFinal"]["solver"] == "PCG"
    assert s["pcorr"] == s["p"] and s["pcorrFinal"] == s["pFinal"]
    assert s["UFinal"] == {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": "1e-06",
                           "relTol": "0.0"}
    assert s["cellDisplacementFinal"] == {"solver": "smoothSolver", "smoother": "symGaussSeidel",
                                          "tolerance": "1e-06", "relTol": "0.0001", "minIter": "2",
                                          "maxIter": "5000"}
    assert pimple["consistent"] == "yes" and pimple["nCorrectors"] == "3"
    assert pimple["nNonOrthogonalCorrectors"] == "1"              # the generator's value stays


@needs_foam
def test_nothing_given_writes_the_generators_fv_solution(tmp_path):
    fv = generated_fv_solution(tmp_path, "")
    s = fv["solvers"]
    gamg = {"solver": "GAMG", "smoother": "DIC", "cacheAgglomeration": "no", "tolerance": "1e-08", "relTol": "0.0"}
    assert s["p"] == s["pFinal"] == s["pcorr"] == s["pcorrFinal"] == gamg
    assert s["U"] == s["UFinal"] == {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": "1e-09",
                                     "relTol": "0.0"}
    assert s["cellDisplacement"]["minIter"] == "200" and "consistent" not in fv["PIMPLE"]


@pytest.mark.skipif(shutil.which("foamDictionary") is None, reason="OpenFOAM (foamDictionary) not installed")
def test_openfoam_reads_the_written_settings(tmp_path):
    """OpenFOAM's own parser reads the values back (foamDictionary, no solver)."""
    case = case_setup.FluidCase(patches={"w": "wall"}, nu=1.0, rho=1.0, dt=0.01, end_time=1.0,
                                solvers={"pFinal": {"rel_tol": 0.0, "min_iter": 3}}, consistent=True)
    case_setup.write_system(case, tmp_path, {})

    def entry(e: str) -> str:
        return subprocess.run(["foamDictionary", "-entry", e, "-value", str(tmp_path / "system" / "fvSolution")],
                              capture_output=True, text=True, check=True, env=case_setup.foam_env()).stdout.strip()
    assert entry("solvers/pFinal/minIter") == "3" and entry("PIMPLE/consistent") == "yes"
