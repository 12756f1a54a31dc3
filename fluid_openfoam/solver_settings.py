"""The fluid's linear-solver and PIMPLE settings in the case file: the tables
``[participants.<name>.solvers.<field>]`` and ``[participants.<name>.pimple]``, declared with
the coupler's schema (coupler/schema.py), and their translation into ``system/fvSolution``.

Keys are the project's snake_case spelling of OpenFOAM's (``rel_tol`` is ``relTol``; the
OpenFOAM spelling is an error naming ours). Nothing given: the generator's fvSolution, unchanged.

Fields and what inherits what (a ``...Final`` dictionary starts from its field's settings, as
``pFinal { $p; relTol 0; }`` does in an OpenFOAM case)::

    p -> pFinal -> pcorrFinal        U -> UFinal
    p -> pcorr                       cellDisplacement -> cellDisplacementFinal

Which dictionary pimpleFoam v1912 reads (pimpleControl.C, fvMatrix::solverDict,
CorrectPhi.C): in the last outer corrector (with ``n_outer_correctors = 1`` the only one) U and
cellDisplacement are solved with their ``Final`` settings; p uses ``p`` in every corrector but
the last, ``pFinal`` in the last; pcorr (the flux correction after each mesh motion) uses
``pcorr`` except in its last non-orthogonal corrector, which uses ``pcorrFinal``.

A ``solver`` that differs from the inherited one drops the inherited preconditioner or smoother
and takes the table's, else its usual companion (:data:`COMPANION`). U's matrix is asymmetric
(convection), the others are symmetric: each field's table lists only the solvers,
preconditioners and smoothers OpenFOAM registers for its kind (lduMatrix run-time tables).
"""

from __future__ import annotations

from coupler.schema import Key, Table, Where

SYMMETRIC_FIELDS = ("p", "pFinal", "pcorr", "pcorrFinal", "cellDisplacement", "cellDisplacementFinal")
ASYMMETRIC_FIELDS = ("U", "UFinal")
KRYLOV = ("PCG", "PBiCG", "PBiCGStab")       # take a preconditioner
SMOOTHED = ("smoothSolver", "GAMG")          # take a smoother
FOAM_NAMES = {"solver": "solver", "preconditioner": "preconditioner", "smoother": "smoother",
              "tolerance": "tolerance", "rel_tol": "relTol", "min_iter": "minIter", "max_iter": "maxIter"}
SOLVER_SPECIFIC = ("preconditioner", "smoother", "cacheAgglomeration", "nSweeps")

# per matrix kind: solvers, preconditioners, smoothers (v1912's lduMatrix tables)
KINDS = {
    "symmetric": (("PCG", "PBiCGStab", "smoothSolver", "GAMG"), ("DIC", "FDIC", "diagonal", "none"),
                  ("DIC", "DICGaussSeidel", "FDIC", "GaussSeidel", "symGaussSeidel", "nonBlockingGaussSeidel")),
    "asymmetric": (("PBiCG", "PBiCGStab", "smoothSolver", "GAMG"), ("DILU", "diagonal", "none"),
                   ("DILU", "DILUGaussSeidel", "GaussSeidel", "symGaussSeidel", "nonBlockingGaussSeidel")),
}
# what a newly chosen solver takes when its table names no preconditioner / smoother
COMPANION = {
    "symmetric": {"PCG": {"preconditioner": "DIC"}, "PBiCGStab": {"preconditioner": "DIC"},
                  "smoothSolver": {"smoother": "symGaussSeidel"}, "GAMG": {"smoother": "DIC"}},
    "asymmetric": {"PBiCG": {"preconditioner": "DILU"}, "PBiCGStab": {"preconditioner": "DILU"},
                   "smoothSolver": {"smoother": "symGaussSeidel"}, "GAMG": {"smoother": "GaussSeidel"}},
}


def _companions_fit(values: dict, where: Where) -> None:
    """A preconditioner goes with a Krylov solver, a smoother with smoothSolver or GAMG, both
    named in the same table; minIter <= maxIter."""
    solver = values.get("solver")
    for key, takes in (("preconditioner", KRYLOV), ("smoother", SMOOTHED)):
        if key in values and solver not in takes:
            raise where.at(key).err(f"goes with solver = {' | '.join(takes)} given in {where.table_name}"
                                    + (f", not {solver!r}" if solver else ""))
    if "min_iter" in values and "max_iter" in values and values["min_iter"] > values["max_iter"]:
        raise where.at("min_iter").err(f"must be <= max_iter ({values['max_iter']}), got {values['min_iter']}")


def _field_table(kind: str) -> Table:
    solvers, preconditioners, smoothers = KINDS[kind]
    return Table({
        "solver": Key(None, kind=str, choices=solvers),
        "preconditioner": Key(None, kind=str, choices=preconditioners),
        "smoother": Key(None, kind=str, choices=smoothers),
        "tolerance": Key(None, kind=float, low=0.0, high=1.0, doc="absolute residual tolerance"),
        "rel_tol": Key(None, kind=float, low=0.0, high=1.0, doc="residual reduction tolerance"),
        "min_iter": Key(None, kind=int, low=0),
        "max_iter": Key(None, kind=int, low=1),
    }, title=f"linear solver of a {kind} matrix", rules=(_companions_fit,),
        renamed={foam: snake for snake, foam in FOAM_NAMES.items() if foam != snake})


SOLVERS = Table({**{f: Key(None, table=_field_table("symmetric")) for f in SYMMETRIC_FIELDS},
                 **{f: Key(None, table=_field_table("asymmetric")) for f in ASYMMETRIC_FIELDS}},
                title="fluid linear solvers (system/fvSolution solvers)")

# case-file key -> FluidCase field
PIMPLE_FIELDS = {"n_correctors": "n_correctors", "n_non_orthogonal_correctors": "n_nonorth",
                 "n_outer_correctors": "n_outer", "consistent": "consistent"}
PIMPLE = Table({
    "n_correctors": Key(None, kind=int, low=1, doc="pressure correctors per outer corrector"),
    "n_non_orthogonal_correctors": Key(None, kind=int, low=0),
    "n_outer_correctors": Key(None, kind=int, low=1),
    "consistent": Key(None, kind=bool, doc="SIMPLEC-consistent pressure-velocity coupling"),
}, title="PIMPLE (system/fvSolution PIMPLE)", renamed={
    "nCorrectors": "n_correctors", "nNonOrthogonalCorrectors": "n_non_orthogonal_correctors",
    "nOuterCorrectors": "n_outer_correctors"})


def check(solvers: dict, source: str = "FluidCase", key: str = "solvers") -> dict:
    """A ``solvers`` table validated (a ConfigError names ``source`` and the key)."""
    return SOLVERS.check(dict(solvers), Where(source, key))


def pimple_arguments(pimple: dict) -> dict:
    """FluidCase keyword arguments of a validated ``pimple`` table (only what it gives)."""
    return {PIMPLE_FIELDS[k]: v for k, v in pimple.items() if v is not None}


def _field(base: dict, given: dict | None, kind: str, gamg_cache: bool) -> dict:
    """``base`` (an fvSolution solver dictionary) with the table ``given`` applied."""
    out = dict(base)
    given = given or {}
    solver = given.get("solver")
    if solver is not None and solver != base.get("solver"):
        rest = {k: v for k, v in base.items() if k not in ("solver", *SOLVER_SPECIFIC)}
        gamg = {"cacheAgglomeration": gamg_cache} if solver == "GAMG" else {}
        out = {"solver": solver, **COMPANION[kind][solver], **gamg, **rest}
    for k, v in given.items():
        out[FOAM_NAMES[k]] = v
    return out


def fv_solvers(defaults: dict, given: dict, gamg_cache: bool = False) -> dict:
    """The ``solvers`` dictionary of fvSolution: ``defaults`` holds the generator's ``p``, ``U``
    and (a moving mesh) ``cellDisplacement``; ``given`` is a validated :data:`SOLVERS` table.
    Inheritance as in the module docstring; with nothing given every field equals its default."""
    def kind(f: str) -> str:
        return "asymmetric" if f in ASYMMETRIC_FIELDS else "symmetric"

    out = {}
    for f, parent in (("p", None), ("pFinal", "p"), ("pcorr", "p"), ("pcorrFinal", "pFinal"),
                      ("U", None), ("UFinal", "U"),
                      ("cellDisplacement", None), ("cellDisplacementFinal", "cellDisplacement")):
        base = defaults.get(f) if parent is None else out.get(parent)
        if base is not None:
            out[f] = _field(base, given.get(f), kind(f), gamg_cache)
    return out
