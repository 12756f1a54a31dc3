"""Case-file validation: every error names the file and the key; the participant registry;
every participant's table checked by its declared schema, with one error type."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from coupler import config as cfg
from coupler import plugins
from coupler.participant import Participant

VALID = """
[run]
end_time = "1 ms"
dt = "0.1 ms"
[coupling]
scheme = "serial-implicit"
max_iterations = 20
[[coupling.convergence]]
type = "relative"
data = "displacement"
limit = 1e-6
[coupling.acceleration]
type = "iqn-ils"
initial_relaxation = 0.02
[participants.fluid]
type = "tube1d.fluid"
length = "50 mm"
[participants.wall]
type = "tube1d.wall"
[[data]]
name = "pressure"
from = "fluid"
to = "wall"
[[data]]
name = "displacement"
from = "wall"
to = "fluid"
mapping = { type = "rbf-wendland-c2", support_radius = "2 mm" }
"""


def write(tmp_path, text, name="case.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def error_of(tmp_path, text):
    p = write(tmp_path, text)
    with pytest.raises(cfg.ConfigError) as exc:
        cfg.load(p)
    msg = str(exc.value)
    assert msg.startswith(str(p)), msg
    return msg


def test_valid_case(tmp_path):
    c = cfg.load(write(tmp_path, VALID))
    assert c.run.windows == 10 and c.run.dt == pytest.approx(1e-4)
    assert c.participants["fluid"].params["length"] == pytest.approx(0.05)
    assert c.coupling.order == ["fluid", "wall"]
    assert c.coupling.acceleration.type == "iqn-ils"
    assert c.data[1].mapping.params == {"support_radius": pytest.approx(0.002)}
    assert c.coupling.implicit


@pytest.mark.parametrize(
    "old,new,key,words",
    [
        ('max_iterations = 20', 'max_iterations = 20\nmax_iter = 3', "coupling.max_iter", "unknown key"),
        ('max_iterations = 20', 'max_iterations = "20"', "coupling.max_iterations", "must be an integer"),
        ('dt = "0.1 ms"', 'dt = "0.1 mm"', "run.dt", "not a time unit"),
        ('length = "50 mm"', 'length = "50 ms"', "participants.fluid.length", "not a length unit"),
        ('length = "50 mm"', 'lenght = 0.05', "participants.fluid.lenght", "unknown key"),
        ('from = "wall"', 'from = "solid"', "data[1].from", "not declared"),
        ('type = "tube1d.wall"', 'type = "tube1d.wal"', "participants.wall.type", "unknown participant type"),
        ('type = "iqn-ils"', 'type = "iqn-xyz"', "coupling.acceleration.type", "unknown acceleration type"),
        ('initial_relaxation = 0.02', 'initial_relax = 0.02', "coupling.acceleration.initial_relax", "unknown key"),
        ('data = "displacement"', 'data = "force"', "coupling.convergence[0].data", "not exchanged"),
        ('limit = 1e-6', 'limit = 1e-6\non = "solid"', "coupling.convergence[0].on", "writer"),
        ('scheme = "serial-implicit"', 'scheme = "gauss-seidel"', "coupling.scheme", "unknown schemes type"),
        ('support_radius = "2 mm"', 'radius = 0.002', "data[1].mapping.radius", "unknown key"),
        ('support_radius = "2 mm"', 'support_radius = "2 s"', "data[1].mapping.support_radius", "not a length unit"),
        ('end_time = "1 ms"', 'end_time = "1.05 ms"', "run.end_time", "whole number"),
        ('max_iterations = 20', 'max_iterations = 20\nlead = ["fluid"]', "coupling.lead", "writes none of the iterated"),
        ('scheme = "serial-implicit"', 'scheme = "serial-explicit"\nlead = ["wall"]', "coupling.lead", "has no lead"),
        ('max_iterations = 20', 'max_iterations = 20\nlead = ["walls"]', "coupling.lead[0]", "not declared"),
        ('on_max', 'on_max', "", ""),
    ],
)
def test_errors_name_file_and_key(tmp_path, old, new, key, words):
    if not key:
        text = VALID.replace("max_iterations = 20", 'max_iterations = 20\non_max_iterations = "ignore"')
        key, words = "coupling.on_max_iterations", "not one of"
    else:
        assert old in VALID
        text = VALID.replace(old, new, 1)
    msg = error_of(tmp_path, text)
    assert f": {key}:" in msg, msg
    assert words in msg, msg


def test_missing_sections_and_participants(tmp_path):
    msg = error_of(tmp_path, VALID.replace("[participants.wall]\ntype = \"tube1d.wall\"\n", ""))
    assert "data[0].to" in msg and "'wall' is not declared" in msg
    msg = error_of(tmp_path, "[run]\ndt = 1e-4\nwindows = 2\n")
    assert ": coupling: missing required key" in msg
    msg = error_of(tmp_path, VALID.replace("[[coupling.convergence]]\ntype = \"relative\"\ndata = \"displacement\"\nlimit = 1e-6\n", ""))
    assert "coupling.convergence" in msg and "implicit" in msg
    msg = error_of(tmp_path, VALID.replace("[run]", "[run\n"))
    assert "TOML syntax error" in msg


def test_reads_writes_checked_before_start(tmp_path):
    from coupler.case import build

    text = VALID.replace('name = "pressure"', 'name = "traction"')
    c = cfg.load(write(tmp_path, text))
    with pytest.raises(cfg.ConfigError) as exc:
        build(c)
    assert "data[0].from" in str(exc.value) and "does not write 'traction'" in str(exc.value)


class _Dummy(Participant):
    reads = {"x": "m"}
    writes = {"y": "m"}

    def start(self):
        return {}


def test_participant_type_by_import_path():
    assert plugins.participant_class("test_coupler_config:_Dummy") is _Dummy
    with pytest.raises(plugins.PluginError):
        plugins.participant_class("test_coupler_config:NoSuchClass")
    with pytest.raises(plugins.PluginError):
        plugins.participant_class("coupler.config:ConfigError")  # not a Participant


def test_participant_types_from_provider_module(tmp_path, monkeypatch):
    pkg = tmp_path / "myroom"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "participant_types.py").write_text('PARTICIPANT_TYPES = {"myroom.dummy": "test_coupler_config:_Dummy"}\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(plugins, "PROVIDER_PACKAGES", ("myroom",))
    assert plugins.participant_types()["myroom.dummy"] == "test_coupler_config:_Dummy"
    assert plugins.participant_class("myroom.dummy") is _Dummy
    # a clash with a built-in name is an error naming both providers
    (pkg / "participant_types.py").write_text('PARTICIPANT_TYPES = {"tube1d.fluid": "test_coupler_config:_Dummy"}\n')
    sys.modules.pop("myroom.participant_types", None)
    with pytest.raises(plugins.PluginError, match="defined twice"):
        plugins.participant_types()


def test_acceleration_scaling_table_and_subset(tmp_path):
    text = VALID.replace('scheme = "serial-implicit"', 'scheme = "parallel-implicit"').replace(
        "initial_relaxation = 0.02",
        'initial_relaxation = 0.02\ndata = ["pressure", "displacement"]\nscaling = { pressure = 1000.0, displacement = 1e-5 }')
    c = cfg.load(write(tmp_path, text))
    assert c.coupling.acceleration.scaling == {"pressure": 1000.0, "displacement": 1e-5}
    bad = text.replace("displacement = 1e-5 }", "disp = 1e-5 }")
    msg = error_of(tmp_path, bad)
    assert ": coupling.acceleration.scaling.disp:" in msg
    msg = error_of(tmp_path, text.replace('scheme = "parallel-implicit"', 'scheme = "serial-explicit"'))
    assert ": coupling.acceleration:" in msg and "explicit" in msg


def test_accelerated_subset_must_be_iterated(tmp_path):
    from coupler.case import build

    # serial scheme: only the displacement (read by the fluid first) is iterated
    text = VALID.replace("initial_relaxation = 0.02", 'initial_relaxation = 0.02\ndata = ["pressure"]')
    c = cfg.load(write(tmp_path, text))
    with pytest.raises(cfg.ConfigError, match="coupling.acceleration.data"):
        build(c)


# -- participant tables: one schema mechanism, one error type, the run's dt --------------------
ROOT = Path(__file__).resolve().parents[1]
FLAP = (ROOT / "cases/perpendicular_flap/case.toml").read_text()
ARCH = (ROOT / "cases/aortic_arch/case.toml").read_text()
CASE_FILES = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "cases").rglob("*.toml")
                    if "studies" not in p.parts)      # study files: checked by the study command


def validate_cli(path):
    """``python -m coupler validate`` in a fresh interpreter: (return code, stderr, modules)."""
    code = ("import runpy, sys; sys.argv = ['coupler', 'validate', sys.argv[1]]\n"
            "try:\n    runpy.run_module('coupler', run_name='__main__')\n"
            "except SystemExit as e:\n    print(sorted(sys.modules), file=sys.stdout); raise")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "1"})
    return out.returncode, out.stderr, out.stdout


def test_unknown_key_in_the_solid_table_fails_validate(tmp_path):
    bad = write(tmp_path, FLAP.replace('model = "linear"', 'model = "linear"\nyoungs_modulus = 4e6'))
    rc, err, modules = validate_cli(bad)
    assert rc == 2, err
    assert f"{bad}: participants.solid.youngs_modulus: unknown key in [participants.solid]" in err, err
    assert "known keys: clamp, degree," in err, err
    assert "dolfinx" not in modules            # the solid's schema is read without its solver


def test_every_case_file_validates_without_dolfinx():
    for case in CASE_FILES:
        rc, err, modules = validate_cli(case)
        assert rc == 0, err
        assert "dolfinx" not in modules and "'mpi4py'" not in modules, case


def test_a_string_is_not_a_number(tmp_path):
    msg = error_of(tmp_path, FLAP.replace("E = 4e6", 'E = "4e6"'))
    assert ": participants.solid.materials.1.E: '4e6' is a string without a unit" in msg, msg
    msg = error_of(tmp_path, FLAP.replace("nu = 0.3", 'nu = "0.3"'))
    assert ": participants.solid.materials.1.nu: must be a number, got str '0.3'" in msg, msg


def test_solid_units_missing_keys_and_materials(tmp_path):
    c = cfg.load(write(tmp_path, FLAP.replace("E = 4e6", 'E = "4 MPa"').replace("x0 = [-0.05", 'x0 = ["-50 mm"')))
    solid = c.participants["solid"].params
    assert solid["materials"]["1"]["E"] == 4e6 and solid["mesh"]["x0"] == [-0.05, 0.0]
    msg = error_of(tmp_path, FLAP.replace("x1 = [0.05, 1.0]", 'x1 = [0.05, "1 s"]'))
    assert ": participants.solid.mesh.x1[1]: unit 's' is not a length unit" in msg, msg
    msg = error_of(tmp_path, FLAP.replace("wet = [1, 2, 4]", "# no wet"))
    assert ": participants.solid.wet: missing required key of [participants.solid]" in msg, msg
    msg = error_of(tmp_path, FLAP.replace("E = 4e6", "mu = 1e6, E = 4e6"))
    assert ": participants.solid.materials.1: give exactly one of E" in msg, msg
    msg = error_of(tmp_path, FLAP.replace("nu = 0.3", "nu = 0.7"))
    assert ": participants.solid.materials.1: invalid material" in msg, msg
    msg = error_of(tmp_path, FLAP.replace('kind = "rectangle"', 'kind = "rectangel"'))
    assert ": participants.solid.mesh.kind: 'rectangel' is not one of: ring, rectangle, gmsh" in msg, msg


def test_participant_dt_is_an_error_naming_run_dt(tmp_path):
    for table in ("fluid", "solid"):
        text = FLAP.replace(f"[participants.{table}]\n", f"[participants.{table}]\ndt = 0.01\n")
        msg = error_of(tmp_path, text)
        assert f": participants.{table}.dt: not a key of [participants.{table}]" in msg, msg
        assert "stated once, as [run] dt" in msg, msg


def test_participants_receive_the_run_dt(tmp_path):
    from fluid_openfoam.participant import OpenFOAMParticipant

    c = cfg.load(write(tmp_path, FLAP.replace("dt = 0.01", "dt = 0.005")))
    assert c.participants["solid"].params["dt"] == 0.005
    fluid = OpenFOAMParticipant.from_config("fluid", c.participants["fluid"].params, tmp_path)
    assert fluid.generator[1]["dt"] == 0.005                 # the deltaT of the generated case


def test_mesh_motion_table_checked_and_old_name_points_to_it(tmp_path):
    c = cfg.load(write(tmp_path, ARCH))
    assert c.participants["fluid"].params["mesh_motion"]["method"] == "distortionStiffened"
    msg = error_of(tmp_path, ARCH.replace('method = "distortionStiffened", n = 2', 'method = "distortionStiffened", n = 12'))
    assert ": participants.fluid.mesh_motion.n: must be <= 10.0" in msg, msg
    msg = error_of(tmp_path, ARCH.replace("t_ramp = 0.1 }", 't_ramp = 0.1, motion = { method = "distortionStiffened" } }'))
    assert ": participants.fluid.generator_params.motion: renamed: give it as" in msg, msg
    assert "[participants.<name>.mesh_motion]" in msg, msg
    msg = error_of(tmp_path, FLAP.replace("two_d = true", 'two_d = true\nmesh_motion = { method = "distortionStiffened" }'))
    assert ": participants.fluid.mesh_motion: generator 'cases.perpendicular_flap.fluid_case:generate' " \
           "takes no mesh-motion table" in msg, msg


def test_one_error_type_for_every_table(tmp_path):
    import mesh_motion.settings as motion
    import solid_fenicsx.config as solid

    assert solid.ConfigError is cfg.ConfigError and motion.ConfigError is cfg.ConfigError
    with pytest.raises(cfg.ConfigError, match=r"case.toml: mesh_motion.nn: unknown key"):
        motion.parse({"method": "distortionStiffened", "nn": 2}, "case.toml")
    with pytest.raises(cfg.ConfigError, match=r"case.toml: wet: must be an integer or an array"):
        solid.validate({**solid_table(), "wet": "left"}, "case.toml")


def solid_table():
    return {"mesh": {"kind": "rectangle", "x0": [0, 0], "x1": [1, 1], "nx": 1, "ny": 1},
            "materials": {"1": {"E": 1e6, "nu": 0.3}}, "wet": 1, "dt": 0.01}


def test_schema_defaults_and_idempotence():
    import solid_fenicsx.config as solid

    once = solid.validate(solid_table())
    assert once["newton"] == {"rtol": 1e-10, "atol": 1e-12, "max_it": 30, "warm_start": True}
    assert once["time"] == {"scheme": "newmark"} and once["materials"]["1"]["rho"] == 0.0
    assert solid.validate(once) == once          # a participant re-checks what the coupler checked
