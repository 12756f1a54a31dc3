"""dynamicMeshDict content (what ``FluidCase.motion`` expects) from a case file's mesh-motion
section, validated up front (docs/decisions.md decision 6: an unknown key or a bad value is an error
that names the key and the file).

A section, e.g. ``[fluid.mesh_motion]`` in a case TOML::

    method    = "seed"          # uniform | inverseDistance | quadraticInverseDistance | seed
    n         = 2               # seed only: stiffening exponent of seed 001 Eq. 27, 0..10
    measure   = "shape"         # seed only: distortion Phi of Eq. 26, "shape" (mu V0/V) | "volume" (V0/V)
    base      = "uniform"       # seed only: the diffusivity E^0 is taken from (see below)
    patches   = ["flap"]        # distance-based diffusivities: the moving walls
    solver    = "elastic"       # laplacian (displacementLaplacian) | elastic (displacementSBRStress);
                                # default elastic for seed (Eq. 28), laplacian otherwise
    tolerance = 1e-10           # cellDisplacement linear-solver tolerance (really reached, see
                                # LINEAR_SOLVER below)

    [fluid.mesh_motion.quality] # the guard's thresholds (mesh_motion.guard)
    min_volume_ratio = 0.05
    min_determinant  = 0.001
    max_non_orthogonality = 80
    max_skewness     = 4

``method = "seed"`` is the distortion-stiffened pseudo-elastic mesh of seed 001 (CMD,
Eqs. 26-32): diffusivity ``distortionStiffened n <measure> <base>`` from libfsiMeshMotion.so, where the cell
modulus is E = E^0 (V^0/V)^n (Eqs. 26-27) and E^0 is the base diffusivity (``uniform``: the
seed's constant E^0; ``inverseDistance``/``quadraticInverseDistance``: E^0 graded from
``patches``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from fluid_openfoam.foam_dict import Raw

ROOT = Path(__file__).resolve().parents[1]
MOTION_LIB = ROOT / "build" / "lib" / "libfsiMeshMotion.so"

METHODS = ("uniform", "inverseDistance", "quadraticInverseDistance", "seed")
MEASURES = ("shape", "volume")
BASES = ("uniform", "inverseDistance", "quadraticInverseDistance")
SOLVERS = {"laplacian": "displacementLaplacian", "elastic": "displacementSBRStress"}
KEYS = ("method", "n", "measure", "base", "patches", "solver", "tolerance", "quality")
QUALITY_KEYS = {"min_volume_ratio": "minVolumeRatio", "min_determinant": "minDeterminant",
                "max_non_orthogonality": "maxNonOrtho", "max_skewness": "maxSkewness"}

# The cellDisplacement linear solver. OpenFOAM normalises the residual by sum|A x - A xavg| +
# sum|b - A xavg|; distance-weighted diffusivities put huge coefficients next to the walls, the
# normalisation becomes huge and PCG "converges" after 1-3 sweeps at any absolute tolerance
# (docs/decisions.md). A floor of sweeps (minIter) makes the solve real; the value below was
# measured on the flap mesh (docs/mesh_motion.md, "Linear solver").
MIN_ITER = 200


class MotionConfigError(ValueError):
    """A bad mesh-motion section; the message names the key and the file."""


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
    solver: str = "laplacian"   # parse() picks "elastic" for method seed
    tolerance: float = 1e-10
    quality: Quality = field(default_factory=Quality)


def _number(sec: dict, key: str, where: str, lo: float | None = None, hi: float | None = None) -> float:
    v = sec[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise MotionConfigError(f"{where}: key {key!r} must be a number, got {v!r}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise MotionConfigError(f"{where}: key {key!r} = {v!r} is outside [{lo}, {hi}]")
    return float(v)


def parse(section: dict, source: str = "<case file>", mesh_patches=None) -> MotionSpec:
    """Validate a mesh-motion section; ``mesh_patches`` (optional) are the mesh's patch names,
    so a misspelt patch is caught before any solver starts."""
    where = f"{source} [mesh_motion]"
    if not isinstance(section, dict):
        raise MotionConfigError(f"{where}: expected a table, got {type(section).__name__}")
    for k in section:
        if k not in KEYS:
            raise MotionConfigError(f"{where}: unknown key {k!r} (allowed: {', '.join(KEYS)})")
    if "method" not in section:
        raise MotionConfigError(f"{where}: missing key 'method' (one of {', '.join(METHODS)})")
    method = section["method"]
    if method not in METHODS:
        raise MotionConfigError(f"{where}: key 'method' = {method!r} is not one of {', '.join(METHODS)}")
    if method != "seed":
        for k in ("n", "measure", "base"):
            if k in section:
                raise MotionConfigError(f"{where}: key {k!r} only applies to method = \"seed\"")
    n = _number(section, "n", where, 0, 10) if "n" in section else 2.0
    measure = section.get("measure", "shape")
    if measure not in MEASURES:
        raise MotionConfigError(f"{where}: key 'measure' = {measure!r} is not one of {', '.join(MEASURES)}")
    base = section.get("base", "uniform")
    if base not in BASES:
        raise MotionConfigError(f"{where}: key 'base' = {base!r} is not one of {', '.join(BASES)}")
    patches = section.get("patches", [])
    if not isinstance(patches, (list, tuple)) or not all(isinstance(p, str) for p in patches):
        raise MotionConfigError(f"{where}: key 'patches' must be a list of patch names")
    distance = method in ("inverseDistance", "quadraticInverseDistance") or \
        (method == "seed" and base != "uniform")
    if distance and not patches:
        raise MotionConfigError(f"{where}: key 'patches' is required for a distance-based diffusivity")
    if mesh_patches is not None:
        for p in patches:
            if p not in mesh_patches:
                raise MotionConfigError(f"{where}: key 'patches': no patch {p!r} in the mesh "
                                        f"(patches: {', '.join(mesh_patches)})")
    # the seed's mesh is an elastostatic body (Eq. 28): linear-elastic solver by default
    solver = section.get("solver", "elastic" if method == "seed" else "laplacian")
    if solver not in SOLVERS:
        raise MotionConfigError(f"{where}: key 'solver' = {solver!r} is not one of {', '.join(SOLVERS)}")
    tol = _number(section, "tolerance", where, 1e-16, 1e-3) if "tolerance" in section else 1e-10
    quality = parse_quality(section.get("quality", {}), f"{where}.quality")
    return MotionSpec(method, n, measure, base, tuple(patches), solver, tol, quality)


def parse_quality(sec: dict, where: str) -> Quality:
    if not isinstance(sec, dict):
        raise MotionConfigError(f"{where}: expected a table")
    for k in sec:
        if k not in QUALITY_KEYS:
            raise MotionConfigError(f"{where}: unknown key {k!r} (allowed: {', '.join(QUALITY_KEYS)})")
    lims = {"min_volume_ratio": (0, 1), "min_determinant": (0, 1),
            "max_non_orthogonality": (0, 90), "max_skewness": (0, None)}
    return Quality(**{k: _number(sec, k, where, *lims[k]) for k in sec})


def _diffusivity_words(kind: str, patches: tuple[str, ...]) -> str:
    plist = "(" + " ".join(patches) + ")"
    if kind == "uniform":
        return "uniform"
    if kind == "inverseDistance":
        return f"inverseDistance {plist}"
    return f"quadratic inverseDistance {plist}"


def diffusivity(spec: MotionSpec) -> str:
    """The ``diffusivity`` entry: stock ones, or the seed's ``distortionStiffened n base``."""
    if spec.method == "seed":
        return f"distortionStiffened {spec.n!r} {spec.measure} {_diffusivity_words(spec.base, spec.patches)}"
    return _diffusivity_words(spec.method, spec.patches)


def motion_dict(spec: MotionSpec, lib: Path = MOTION_LIB) -> dict:
    """dynamicMeshDict entries (without ``dynamicFvMesh``, which FluidCase adds)."""
    libs = ["libfvMotionSolvers.so"]
    if spec.method == "seed":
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
