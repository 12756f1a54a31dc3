"""dynamicMeshDict content (what ``FluidCase.motion`` expects) from a case file's mesh-motion
section, validated up front against :data:`SCHEMA` (coupler/schema.py; docs/decisions.md decision 6:
an unknown key or a bad value is a ConfigError that names the key and the file). In a case file
the section is the fluid participant's ``[participants.fluid.mesh_motion]`` table, checked by
``python -m coupler validate``.

A section, e.g. ``[participants.fluid.mesh_motion]`` in a case TOML::

    method    = "distortionStiffened"   # uniform | inverseDistance | quadraticInverseDistance
                                      # | distortionStiffened
    n         = 2               # distortionStiffened only: stiffening exponent (arch paper Eq. 27), 0..10
    measure   = "shape"         # distortionStiffened only: distortion Phi of Eq. 26, "shape" (mu V0/V) | "volume" (V0/V)
    base      = "uniform"       # distortionStiffened only: the diffusivity E^0 is taken from (see below)
    patches   = ["flap"]        # distance-based diffusivities: the moving walls
    solver    = "elastic"       # laplacian (displacementLaplacian) | elastic (displacementSBRStress);
                                # default elastic for distortionStiffened (Eq. 28), laplacian otherwise

The motion's linear-solver tolerance is the fluid's ``solvers.cellDisplacement`` table, and the
mesh-quality guard's thresholds are the fluid generator's ``mesh_quality`` (``FluidCase``); both
old keys of this table (``tolerance``, ``quality``) are errors naming those places.

``method = "distortionStiffened"`` is the distortion-stiffened pseudo-elastic mesh of the
aortic-arch paper (docs/references.md section 7; CMD, Eqs. 26-32): diffusivity ``distortionStiffened n <measure> <base>`` from libfsiMeshMotion.so, where the cell
modulus is E = E^0 (V^0/V)^n (Eqs. 26-27) and E^0 is the base diffusivity (``uniform``: the
paper's constant E^0; ``inverseDistance``/``quadraticInverseDistance``: E^0 graded from
``patches``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from coupler.schema import ConfigError, Key, Table, Where
from fluid_openfoam.foam_dict import Raw

__all__ = ["ConfigError", "SCHEMA", "parse", "parse_quality", "from_section", "motion_dict"]

ROOT = Path(__file__).resolve().parents[1]
MOTION_LIB = ROOT / "build" / "lib" / "libfsiMeshMotion.so"

STIFFENED = "distortionStiffened"
METHODS = ("uniform", "inverseDistance", "quadraticInverseDistance", STIFFENED)
MEASURES = ("shape", "volume")
BASES = ("uniform", "inverseDistance", "quadraticInverseDistance")
SOLVERS = {"laplacian": "displacementLaplacian", "elastic": "displacementSBRStress"}
QUALITY_KEYS = {"min_volume_ratio": "minVolumeRatio", "min_determinant": "minDeterminant",
                "max_non_orthogonality": "maxNonOrtho", "max_skewness": "maxSkewness"}

# The cellDisplacement linear solver. OpenFOAM normalises the residual by sum|A x - A xavg| +
# sum|b - A xavg|; distance-weighted diffusivities put huge coefficients next to the walls, the
# normalisation becomes huge and PCG "converges" after 1-3 sweeps at any absolute tolerance
# (docs/decisions.md). A floor of sweeps (minIter) makes the solve real; the value below was
# measured on the flap mesh (docs/results/mesh_motion.md, "Linear-solver tolerance").
MIN_ITER = 200


@dataclass(frozen=True)
class Quality:
    """Guard thresholds (None: not checked). Inverted cells (V <= 0) are always a breach."""
    min_volume_ratio: float | None = None
    min_determinant: float | None = None
    max_non_orthogonality: float | None = None
    max_skewness: float | None = None

    def foam_entries(self) -> dict:
        return {QUALITY_KEYS[k]: float(v) for k, v in self.__dict__.items() if v is not None}


@dataclass(frozen=True)
class MotionSpec:
    method: str
    n: float = 2.0
    measure: str = "shape"
    base: str = "uniform"
    patches: tuple[str, ...] = ()
    solver: str = "laplacian"   # parse() picks "elastic" for the distortion-stiffened method


def _stiffened_only(values: dict, where: Where) -> None:
    if values["method"] != STIFFENED:
        for k in ("n", "measure", "base"):
            if k in values:
                raise where.at(k).err(f'only applies to method = "{STIFFENED}"')


def _distance_patches(values: dict, where: Where) -> None:
    distance = values["method"] in ("inverseDistance", "quadraticInverseDistance") or \
        (values["method"] == STIFFENED and values.get("base", "uniform") != "uniform")
    if distance and not values["patches"]:
        raise where.at("patches").err("required for a distance-based diffusivity (the moving walls)")


QUALITY = Table({
    "min_volume_ratio": Key(None, kind=float, low=0.0, high=1.0),
    "min_determinant": Key(None, kind=float, low=0.0, high=1.0),
    "max_non_orthogonality": Key(None, kind=float, low=0.0, high=90.0),
    "max_skewness": Key(None, kind=float, low=0.0),
}, title="mesh-quality guard")

# Defaults of n, measure, base and solver depend on the method: parse() applies them.
SCHEMA = Table({
    "method": Key(kind=str, choices=METHODS, renamed=(("seed", STIFFENED),)),
    "n": Key(None, kind=float, low=0.0, high=10.0, doc="stiffening exponent of the arch paper's Eq. 27"),
    "measure": Key(None, kind=str, choices=MEASURES),
    "base": Key(None, kind=str, choices=BASES),
    "patches": Key([], items=Key(kind=str)),
    "solver": Key(None, kind=str, choices=tuple(SOLVERS)),
}, title="mesh motion", rules=(_stiffened_only, _distance_patches),
   renamed={"tolerance": "the fluid's solvers.cellDisplacement.tolerance",
            "quality": "the fluid generator's mesh_quality"})


def parse(section: dict, source: str = "<case file>", mesh_patches=None, key: str = "mesh_motion") -> MotionSpec:
    """Validate a mesh-motion section (:data:`SCHEMA`; errors name ``source`` and ``key``);
    ``mesh_patches`` (optional) are the mesh's patch names, so a misspelt patch is caught
    before any solver starts."""
    where = Where(source, key)
    v = SCHEMA.check(section, where)
    if mesh_patches is not None:
        for p in v["patches"]:
            if p not in mesh_patches:
                raise where.at("patches").err(f"no patch {p!r} in the mesh (patches: {', '.join(mesh_patches)})")
    # the distortion-stiffened mesh is an elastostatic body (Eq. 28): linear-elastic solver by default
    solver = v.get("solver") or ("elastic" if v["method"] == STIFFENED else "laplacian")
    return MotionSpec(v["method"], v.get("n", 2.0), v.get("measure", "shape"), v.get("base", "uniform"),
                      tuple(v["patches"]), solver)


def parse_quality(sec: dict, source: str, key: str = "quality") -> Quality:
    return Quality(**QUALITY.check(sec, Where(source, key)))


def _diffusivity_words(kind: str, patches: tuple[str, ...]) -> str:
    plist = "(" + " ".join(patches) + ")"
    if kind == "uniform":
        return "uniform"
    if kind == "inverseDistance":
        return f"inverseDistance {plist}"
    return f"quadratic inverseDistance {plist}"


def diffusivity(spec: MotionSpec) -> str:
    """The ``diffusivity`` entry: stock ones, or ``distortionStiffened n measure base``."""
    if spec.method == STIFFENED:
        return f"distortionStiffened {spec.n!r} {spec.measure} {_diffusivity_words(spec.base, spec.patches)}"
    return _diffusivity_words(spec.method, spec.patches)


def motion_dict(spec: MotionSpec, lib: Path = MOTION_LIB) -> dict:
    """dynamicMeshDict entries (without ``dynamicFvMesh``, which FluidCase adds)."""
    libs = ["libfvMotionSolvers.so"]
    if spec.method == STIFFENED:
        libs.append(str(lib))
    solver = SOLVERS[spec.solver]
    return {"motionSolverLibs": libs, "solver": solver,
            f"{solver}Coeffs": {"diffusivity": Raw(diffusivity(spec))}}


def linear_solver(tolerance: float = 1e-10, min_iter: int = MIN_ITER) -> dict:
    """fvSolution entry for cellDisplacement (and ...Final) that really converges."""
    return {"solver": "PCG", "preconditioner": "DIC", "tolerance": float(tolerance), "relTol": 0.0,
            "minIter": int(min_iter), "maxIter": 5000}


def quality_function(quality: Quality, abort: bool = True, lib: Path = MOTION_LIB) -> dict:
    """controlDict function object entry for the fsiMeshQuality guard (mesh_motion.guard)."""
    return {"type": "fsiMeshQuality", "libs": [str(lib)], **quality.foam_entries(), "abort": bool(abort)}


def from_section(section: dict, source: str = "<case file>", mesh_patches=None) -> dict:
    """One call: validated section -> dynamicMeshDict content."""
    return motion_dict(parse(section, source, mesh_patches))
