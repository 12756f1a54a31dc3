"""mesh_motion: the seed's distortion measure and stiffening law (seed 001 Eqs. 26-27) on
hand-built cells with exact numbers, the settings generator's validation, and real OpenFOAM
(moveMesh) motions of a coarse flap mesh with libfsiMeshMotion."""

from __future__ import annotations

import numpy as np
import pytest

from mesh_motion import distortion as dist
from mesh_motion import settings
from mesh_motion.settings import ConfigError

CUBE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)


def test_hex_volume_and_volume_distortion_exact():
    assert dist.hex_volume(CUBE) == pytest.approx(1.0, abs=1e-15)
    half = CUBE * [0.5, 1, 1]                       # compressed to half in x
    assert dist.hex_volume(half) == pytest.approx(0.5, abs=1e-15)
    assert dist.normalised_distortion(0.5, 1.0) == 2.0          # Eq. 26: V0/V
    sheared = CUBE + np.outer(CUBE[:, 1], [0.5, 0, 0])           # x += y/2: volume kept
    assert dist.hex_volume(sheared) == pytest.approx(1.0, abs=1e-15)
    assert dist.normalised_distortion(dist.hex_volume(sheared), 1.0) == pytest.approx(1.0, abs=1e-15)
    mirrored = CUBE * [-1, 1, 1]                    # inverted: V = -1, clamped
    assert dist.hex_volume(mirrored) == pytest.approx(-1.0, abs=1e-15)
    assert dist.normalised_distortion(-1.0, 1.0) == pytest.approx(1.0 / dist.VOLUME_FLOOR)


def test_shape_distortion_exact():
    assert dist.shape_distortion(CUBE, 2.0 * CUBE @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])) == \
        pytest.approx(1.0)                          # scaled rotation: no distortion
    sheared = CUBE + np.outer(CUBE[:, 1], [0.5, 0, 0])
    assert dist.shape_distortion(CUBE, sheared, d=3) == pytest.approx(3.25 / 3)
    assert dist.shape_distortion(CUBE, sheared, d=2) == pytest.approx(1.125)
    half = CUBE * [0.5, 1, 1]
    assert dist.shape_distortion(CUBE, half, d=2) == pytest.approx(1.25)   # (0.25 + 1)/(2 * 0.5)


def test_stiffening_law():
    assert dist.stiffening(2.0, 2) == 4.0                       # Eq. 27, seed default n = 2
    assert dist.stiffening(2.0, 0) == 1.0
    assert dist.stiffening(2.0, 10) == 1024.0
    np.testing.assert_array_equal(dist.stiffening([1.0, 0.5, 3.0], 3), [1.0, 0.125, 27.0])
    with pytest.raises(ValueError, match="outside"):
        dist.stiffening(2.0, 11)


@pytest.mark.parametrize("section, message", [
    ({}, "mesh_motion.method: missing required key"),
    ({"method": "laplace"}, "mesh_motion.method: 'laplace' is not one of"),
    ({"method": "distortionStiffened", "nn": 2}, "mesh_motion.nn: unknown key"),
    ({"method": "distortionStiffened", "n": 11}, "mesh_motion.n: must be <= 10"),
    ({"method": "distortionStiffened", "n": "2"}, "mesh_motion.n: must be a number"),
    ({"method": "uniform", "n": 2}, "mesh_motion.n: only applies"),
    ({"method": "distortionStiffened", "measure": "jacobian"}, "mesh_motion.measure: 'jacobian' is not one of"),
    ({"method": "inverseDistance"}, "mesh_motion.patches: required"),
    ({"method": "inverseDistance", "patches": ["flapp"]}, "no patch 'flapp'"),
    ({"method": "distortionStiffened", "solver": "fem"}, "mesh_motion.solver: 'fem' is not one of"),
    ({"method": "seed"}, "mesh_motion.method: 'seed' is renamed: use 'distortionStiffened'"),
    ({"method": "uniform", "tolerance": 1e-8}, "mesh_motion.tolerance: renamed: give it as the fluid's solvers.cellDisplacement"),
    ({"method": "uniform", "quality": {"max_skewness": 4}}, "mesh_motion.quality: renamed: give it as the fluid generator's mesh_quality"),
])
def test_settings_validation_names_the_key(section, message):
    with pytest.raises(ConfigError, match=message) as exc:
        settings.parse(section, "case.toml", mesh_patches=["flap", "inlet"])
    assert "case.toml" in str(exc.value)


def test_settings_dynamic_mesh_dict():
    d = settings.from_section({"method": "distortionStiffened", "n": 2}, "case.toml")
    assert d["solver"] == "displacementSBRStress"
    assert d["motionSolverLibs"] == ["libfvMotionSolvers.so", str(settings.MOTION_LIB)]
    assert d["displacementSBRStressCoeffs"]["diffusivity"] == "distortionStiffened 2.0 shape uniform"
    d = settings.from_section({"method": "quadraticInverseDistance", "patches": ["flap"]})
    assert d == {"motionSolverLibs": ["libfvMotionSolvers.so"], "solver": "displacementLaplacian",
                 "displacementLaplacianCoeffs": {"diffusivity": "quadratic inverseDistance (flap)"}}
    ls = settings.linear_solver(1e-10)
    assert ls["minIter"] == settings.MIN_ITER and ls["relTol"] == 0.0


# -- real OpenFOAM motions ------------------------------------------------------------------
@pytest.fixture(scope="module")
def coarse_flap(tmp_path_factory):
    if not settings.MOTION_LIB.exists():
        pytest.skip("libfsiMeshMotion.so not built (make setup)")
    from cases.perpendicular_flap.fluid_case import flap_fluid_case, write_flap_fluid
    return write_flap_fluid(flap_fluid_case(), tmp_path_factory.mktemp("mm") / "mesh", 0.5)


def _push(mesh, work, section, tip=0.2, steps=10, quality=settings.Quality()):
    from cases.perpendicular_flap import mesh as flap_mesh
    from mesh_motion.movemesh import Bending, push
    bnd = {n: ("empty" if r == "empty" else "fixed") for n, r in flap_mesh.PATCHES.items()}
    return push(mesh, work, bnd, settings.from_section(section), quality,
                Bending("flap", tip / steps, steps))


def test_stiffened_n2_keeps_cells_larger_than_uniform(coarse_flap, tmp_path):
    uni = _push(coarse_flap, tmp_path / "uniform", {"method": "uniform"})
    seed = _push(coarse_flap, tmp_path / "seed", {"method": "distortionStiffened", "n": 2})
    assert len(uni.rows) == len(seed.rows) == 10 and uni.first_bad is None and seed.first_bad is None
    u, s = uni.rows[-1]["minVolRatio"], seed.rows[-1]["minVolRatio"]
    assert 0 < u < 1 and s > u + 0.05, (u, s)


def test_stiffened_n0_is_the_base_diffusivity_exactly(coarse_flap, tmp_path):
    """E/E0 = Phi~^0 = 1: the stiffened Laplacian with n = 0 is the uniform one, bit for bit."""
    uni = _push(coarse_flap, tmp_path / "uniform", {"method": "uniform"}, steps=3)
    n0 = _push(coarse_flap, tmp_path / "n0", {"method": "distortionStiffened", "n": 0, "solver": "laplacian"}, steps=3)
    assert [r["minVolRatio"] for r in uni.rows] == [r["minVolRatio"] for r in n0.rows]
    assert [r["maxNonOrtho"] for r in uni.rows] == [r["maxNonOrtho"] for r in n0.rows]


def test_guard_names_window_and_cell(coarse_flap, tmp_path):
    from mesh_motion.guard import MeshQualityError, MeshQualityGuard, read_quality
    r = _push(coarse_flap, tmp_path / "g", {"method": "uniform"}, steps=4)
    assert read_quality(tmp_path / "g")[0]["event"] == "start"
    assert read_quality(tmp_path / "g")[0]["minVolRatio"] == 1.0       # V0 from points0 = V at start
    q = settings.Quality(min_volume_ratio=r.rows[1]["minVolRatio"] + 1e-9)
    guard = MeshQualityGuard(tmp_path / "g", q)
    with pytest.raises(MeshQualityError, match=r"window 7 .*worst cell: cell \d+ on rank 0 at \(") as exc:
        guard.check(7)
    assert exc.value.row["time"] == 2.0                  # the first motion below the threshold
    assert guard.check(8) is None                        # nothing new since


def test_abort_stops_movemesh_at_first_breach(coarse_flap, tmp_path):
    r = _push(coarse_flap, tmp_path / "a", {"method": "uniform"}, tip=1.0, steps=20,
              quality=settings.Quality(max_non_orthogonality=80.0))
    assert r.first_bad is r.rows[-1] and r.rows[-1]["status"] == "breach"
    assert 0.1 < r.max_tip < 1.0 and r.max_tip == pytest.approx(0.05 * (len(r.rows) - 1))
