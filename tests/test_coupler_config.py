"""Case-file validation: every error names the file and the key; the participant registry."""

import sys
import textwrap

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
        ('length = "50 mm"', 'lenght = 0.05', "participants.fluid.lenght", "unknown parameter"),
        ('from = "wall"', 'from = "solid"', "data[1].from", "not declared"),
        ('type = "tube1d.wall"', 'type = "tube1d.wal"', "participants.wall.type", "unknown participant type"),
        ('type = "iqn-ils"', 'type = "iqn-xyz"', "coupling.acceleration.type", "unknown acceleration type"),
        ('initial_relaxation = 0.02', 'initial_relax = 0.02', "coupling.acceleration.initial_relax", "unknown parameter"),
        ('data = "displacement"', 'data = "force"', "coupling.convergence[0].data", "not exchanged"),
        ('limit = 1e-6', 'limit = 1e-6\non = "solid"', "coupling.convergence[0].on", "writer"),
        ('scheme = "serial-implicit"', 'scheme = "gauss-seidel"', "coupling.scheme", "unknown schemes type"),
        ('support_radius = "2 mm"', 'radius = 0.002', "data[1].mapping.radius", "unknown parameter"),
        ('support_radius = "2 mm"', 'support_radius = "2 s"', "data[1].mapping.support_radius", "not a length unit"),
        ('end_time = "1 ms"', 'end_time = "1.05 ms"', "run.end_time", "whole number"),
        ('max_iterations = 20', 'max_iterations = 20\nlead = ["wall"]', "coupling.lead", "only parallel-implicit"),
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
