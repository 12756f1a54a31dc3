"""Schemes: the order of participant hooks, policies, histories (with recording participants)."""

import numpy as np
import pytest

from coupler.acceleration.wrapper import AcceleratedData
from coupler.convergence.criteria import Criteria
from coupler.history import History, read
from coupler.observers import IterationRecord, Observer, Timing, WindowRecord
from coupler.participant import InterfaceMesh, Participant
from coupler.plugins import create, plugin_class
from coupler.schemes.base import CoupledData, CouplingError

LOG = []


class Linear(Participant):
    """y = a * x + b on a 3-point mesh, logging every hook."""

    def __init__(self, name, reads, writes, a, b):
        super().__init__()
        self.name, self.reads, self.writes, self.a, self.b = name, {reads: "m"}, {writes: "m"}, a, b
        self.rd, self.wr = reads, writes
        self.components = {writes: 1}

    def start(self):
        LOG.append((self.name, "start"))
        return {"m": InterfaceMesh("m", np.eye(3))}

    def solve_begin(self, window, inputs):
        LOG.append((self.name, "begin", window.index, window.iteration))
        self._out = {self.wr: self.a * inputs[self.rd] + self.b}

    def solve_end(self):
        LOG.append((self.name, "end"))
        return self._out

    def save_state(self):
        LOG.append((self.name, "save"))

    def restore_state(self):
        LOG.append((self.name, "restore"))

    def accept(self, window):
        LOG.append((self.name, "accept", window.index))


def make(scheme, acc=None, max_iterations=50, policy="error", history=None, limit=1e-10, solid_gain=-2.0,
         lead=None):
    """The linear pair under ``scheme``; its observers: a Timing, then the history if given."""
    LOG.clear()
    # fixed point: d = -2 f + 1, f = 3 d + 1  ->  d = -2 (3 d + 1) + 1 -> d = -1/7 (GS gain -6)
    parts = {"fluid": Linear("fluid", "d", "f", 3.0, 1.0), "solid": Linear("solid", "f", "d", solid_gain, 1.0)}
    meshes = {k: p.start() for k, p in parts.items()}
    nn = lambda: create("mapping", "nearest-neighbour").build(meshes["fluid"]["m"], meshes["solid"]["m"])
    data = [CoupledData("f", "fluid", "solid", nn(), (3, 1)), CoupledData("d", "solid", "fluid", nn(), (3, 1))]
    cls = plugin_class("schemes", scheme)
    names = ["f", "d"] if cls.parallel else ["d"]
    wrapper = None
    if acc is not None:
        wrapper = AcceleratedData(create("acceleration", *acc[:1], **acc[1]), names, {n: (3, 1) for n in names},
                                  "value" if cls.parallel else "none")
    crit = Criteria([create("convergence", "absolute", data=n, limit=limit) for n in names])
    LOG.clear()
    options = {"lead": lead} if lead is not None else {}
    return cls(parts, data, order=["fluid", "solid"], criteria=crit, accelerator=wrapper,
               predictor=create("predictors", "constant"), max_iterations=max_iterations,
               on_max_iterations=policy, observers=[Timing()] + ([history] if history else []), **options)


def iterations(s) -> list[int]:
    return s.observers[0].iterations


def test_serial_explicit_order():
    s = make("serial-explicit")
    s.run(2, 0.1)
    # every scheme checkpoints at the window start (an abort can write the last accepted window)
    assert LOG == [
        ("fluid", "save"), ("solid", "save"),
        ("fluid", "begin", 1, 1), ("fluid", "end"), ("solid", "begin", 1, 1), ("solid", "end"),
        ("fluid", "accept", 1), ("solid", "accept", 1),
        ("fluid", "save"), ("solid", "save"),
        ("fluid", "begin", 2, 1), ("fluid", "end"), ("solid", "begin", 2, 1), ("solid", "end"),
        ("fluid", "accept", 2), ("solid", "accept", 2),
    ]
    # loose coupling: window 1 fluid sees d = 0 -> f = 1 -> d = -1; window 2: f = -2, d = 5
    np.testing.assert_allclose(s.data["d"].value, 5.0)


def test_parallel_begins_all_before_ending_any():
    s = make("parallel-implicit", acc=("iqn-ils", {"initial_relaxation": 0.1}))
    s.run(1, 0.1)
    begins = [i for i, e in enumerate(LOG) if e[1] == "begin"]
    ends = [i for i, e in enumerate(LOG) if e[1] == "end"]
    for k in range(0, len(begins), 2):  # per iteration: begin, begin, end, end
        assert begins[k] < begins[k + 1] < ends[k] < ends[k + 1]
    np.testing.assert_allclose(s.data["d"].value, -1 / 7, atol=1e-9)
    np.testing.assert_allclose(s.data["f"].value, 3 * (-1 / 7) + 1, atol=1e-9)


def test_implicit_checkpoint_protocol_and_convergence():
    s = make("serial-implicit", acc=("iqn-ils", {"initial_relaxation": 0.1}))
    s.run(1, 0.1)
    kinds = [e[1] for e in LOG if e[0] == "fluid"]
    # save at window start, restore before every repeat, accept at the end
    assert kinds[0] == "save" and kinds[-1] == "accept"
    n_it = iterations(s)[0]
    assert kinds.count("begin") == n_it and kinds.count("restore") == n_it - 1
    assert n_it == 3  # linear scalar-per-point problem: relaxation step, secant step, check
    np.testing.assert_allclose(s.data["d"].value, -1 / 7, atol=1e-12)


def test_plain_gauss_seidel_diverges_and_error_policy(tmp_path):
    h = History(tmp_path / "h.h5", ["f", "d"], ["fluid", "solid"])
    s = make("serial-implicit", max_iterations=5, history=h)
    with pytest.raises(CouplingError, match="not converged in 5 iterations"):
        s.run(2, 0.1)
    hist = read(tmp_path / "h.h5")
    assert len(hist["iterations"]["window"]) == 5
    assert "not converged" in hist["warnings"][0]


def test_accept_policy_records_warning(tmp_path):
    h = History(tmp_path / "h.h5", ["f", "d"], ["fluid", "solid"])
    s = make("serial-implicit", acc=("constant", {"omega": 0.1}), max_iterations=3, policy="accept", history=h)
    s.run(2, 0.1)
    hist = read(tmp_path / "h.h5")
    np.testing.assert_array_equal(hist["windows"]["iterations"], [3, 3])
    np.testing.assert_array_equal(hist["windows"]["converged"], [0, 0])
    assert len(hist["warnings"]) == 2 and len(s.observers[0].warnings) == 2
    # the factor applied after each iteration; none after the last iteration of a window
    np.testing.assert_allclose(hist["iterations"]["relaxation"], [0.1, 0.1, np.nan] * 2)
    np.testing.assert_allclose(hist["windows"]["relaxation"], [0.1, 0.1])
    assert set(hist["windows"]["participant_time"]) == {"fluid", "solid"}


def test_aitken_converges_on_linear_pair():
    s = make("serial-implicit", acc=("aitken", {"initial_relaxation": 0.1}))
    s.run(3, 0.1)
    np.testing.assert_allclose(s.data["d"].value, -1 / 7, atol=1e-10)
    # window 1: x0 = 0, r0 = -1, x1 = -0.1 (omega 0.1); r1 = -0.3, omega1 = -0.1 (-1)(0.7)/0.49 = 1/7
    # -> x2 = -1/7 exact, checked in iteration 3; windows 2, 3 start at the fixed point
    assert iterations(s) == [3, 1, 1]


def test_parallel_explicit_reads_previous_window():
    s = make("parallel-explicit")
    s.run(2, 0.1)
    # window 1: fluid reads d = 0 -> f = 1, solid reads f = 0 -> d = 1;
    # window 2: fluid reads d = 1 -> f = 4, solid reads f = 1 -> d = -1
    np.testing.assert_allclose(s.data["f"].value, 4.0)
    np.testing.assert_allclose(s.data["d"].value, -1.0)
    assert [e[1] for e in LOG[2:6]] == ["begin", "begin", "end", "end"]
    assert [e[1] for e in LOG].count("save") == 4 and not any(e[1] == "restore" for e in LOG)


def test_three_participant_serial_sweep_iterates_back_edges_only():
    # seed 001's loose order: fluid -> solid -> mesh; the fluid reads the mesh's data
    LOG.clear()
    parts = {
        "fluid": Linear("fluid", "m", "f", 1.0, 1.0),
        "solid": Linear("solid", "f", "d", 2.0, 0.0),
        "mesh": Linear("mesh", "d", "m", 0.5, 0.0),
    }
    meshes = {k: p.start() for k, p in parts.items()}
    nn = lambda a, b: create("mapping", "nearest-neighbour").build(meshes[a]["m"], meshes[b]["m"])
    data = [CoupledData("f", "fluid", "solid", nn("fluid", "solid"), (3, 1)),
            CoupledData("d", "solid", "mesh", nn("solid", "mesh"), (3, 1)),
            CoupledData("m", "mesh", "fluid", nn("mesh", "fluid"), (3, 1))]
    cls = plugin_class("schemes", "serial-explicit")
    s = cls(parts, data, order=["fluid", "solid", "mesh"], predictor=create("predictors", "constant"))
    assert s.iterated == ["m"]
    LOG.clear()
    s.run(1, 0.1)
    assert [e[0] for e in LOG if e[1] == "begin"] == ["fluid", "solid", "mesh"]
    # m = 0 -> f = 1 -> d = 2 -> m = 1
    np.testing.assert_allclose(s.data["m"].value, 1.0)


def test_units():
    from coupler.units import UnitError, quantity

    assert quantity("10 mmHg", "pressure") == pytest.approx(1333.22387415)
    assert quantity("0.1 ms", "time") == pytest.approx(1e-4)
    assert quantity(5, "length") == 5.0
    with pytest.raises(UnitError, match="not a length unit"):
        quantity("5 kg", "length")
    with pytest.raises(UnitError):
        quantity(True, "time")


def test_parallel_starts_separate_processes_first():
    from coupler.participant import Needs

    s = make("parallel-explicit")
    s.order = ["solid", "fluid"]
    s.participants["fluid"].needs = Needs(separate_process=True)
    LOG.clear()
    s.run(1, 0.1)
    assert [e[0] for e in LOG if e[1] == "begin"] == ["fluid", "solid"]


def test_parallel_lead_carries_an_insensitive_solid_to_the_fluid_in_one_sweep():
    """A solid whose output ignores its load (d = 1, the limit of a heavy structure in one
    window) and a fluid f = 3 d + 1. Plain Jacobi with omega = 1 needs three iterations (the
    solid's answer reaches the fluid only in the second sweep, and the third confirms it); with
    the solid as lead, the fluid sees d = 1 already in the first sweep: two iterations, the
    same fixed point (d = 1, f = 4), and the led field's first residual is exactly zero."""
    runs = {}
    for lead in (None, ["solid"]):
        s = make("parallel-implicit", acc=("constant", {"omega": 1.0}), solid_gain=0.0, lead=lead)
        s.run(1, 0.1)
        runs[bool(lead)] = s
        np.testing.assert_allclose(s.data["d"].value, 1.0)
        np.testing.assert_allclose(s.data["f"].value, 4.0)
    assert iterations(runs[False]) == [3]
    assert iterations(runs[True]) == [2]
    begins = [e[0] for e in LOG if e[1] == "begin" and e[3] == 1]
    assert begins == ["solid", "fluid"]          # the lead solves first, alone, in iteration 1
    assert [e[0] for e in LOG if e[1] == "begin" and e[3] == 2] == ["fluid", "solid"]


def test_lead_on_a_coupled_pair_reaches_the_same_fixed_point():
    """With a load-sensitive solid (d = -2 f + 1) the lead is only a better first iterate: the
    converged window is the fixed point d = -1/7, f = 4/7 with or without it."""
    for lead in (None, ["solid"]):
        s = make("parallel-implicit", acc=("iqn-ils", {"initial_relaxation": 0.1}), lead=lead)
        s.run(3, 0.1)
        np.testing.assert_allclose(s.data["d"].value, -1.0 / 7.0, atol=1e-9)
        np.testing.assert_allclose(s.data["f"].value, 4.0 / 7.0, atol=1e-9)


class Events(Observer):
    """Every event, in order, with what it carries."""

    def __init__(self):
        self.log = []

    def run_started(self, scheme):
        self.log.append(("run_started",))

    def window_started(self, scheme, window):
        self.log.append(("window_started", window.index, window.iteration))

    def iteration_done(self, scheme, window, record):
        assert isinstance(record, IterationRecord) and record.k == window.iteration
        self.log.append(("iteration_done", window.index, record.k))

    def window_accepted(self, scheme, window, record):
        assert isinstance(record, WindowRecord) and record.iterations == window.iteration
        assert set(record.timings.participants) == {"fluid", "solid"} and record.timings.wall > 0
        self.log.append(("window_accepted", window.index, record.iterations, record.converged))

    def run_finished(self, scheme, error):
        self.log.append(("run_finished", error))


def test_observer_events_in_order_and_returned_by_run():
    s = make("serial-implicit", acc=("aitken", {"initial_relaxation": 0.1}))
    ev = Events()
    s.observers.append(ev)
    assert s.run(2, 0.1) == s.observers
    assert ev.log == [("run_started",),
                      ("window_started", 1, 1), ("iteration_done", 1, 1), ("iteration_done", 1, 2),
                      ("iteration_done", 1, 3), ("window_accepted", 1, 3, True),
                      ("window_started", 2, 1), ("iteration_done", 2, 1), ("window_accepted", 2, 1, True),
                      ("run_finished", None)]


def test_failed_run_tells_observers_why():
    s = make("serial-implicit", max_iterations=5)
    ev = Events()
    s.observers.append(ev)
    with pytest.raises(CouplingError):
        s.run(2, 0.1)
    assert ev.log[-1][0] == "run_finished" and isinstance(ev.log[-1][1], CouplingError)
    assert not any(e[0] == "window_accepted" for e in ev.log)


def test_predictor_history_length_sets_the_kept_past():
    for predictor, kept in (("constant", 1), ("linear", 2), ("quadratic", 3)):
        s = make("serial-implicit", acc=("aitken", {"initial_relaxation": 0.1}))
        s.predictor = create("predictors", predictor)
        s.run(4, 0.1)
        assert len(s.data["d"].past) == kept and s.data["f"].past == []   # f is not iterated


def test_serial_lead_must_write_iterated_data():
    """serial-implicit [fluid, solid]: the fluid writes f, which nobody reads before it is
    written; as a lead its pre-solve would only be repeated, so it is refused, naming why."""
    with pytest.raises(CouplingError, match="writes none of the iterated data"):
        make("serial-implicit", acc=("aitken", {"initial_relaxation": 0.1}), lead=["fluid"])
    s = make("serial-implicit", acc=("aitken", {"initial_relaxation": 0.1}), lead=["solid"])
    assert s.predicted == ["d", "f"]     # the lead's load is predicted too (kept for the predictor)
    s.run(3, 0.1)
    np.testing.assert_allclose(s.data["d"].value, -1 / 7, atol=1e-10)
