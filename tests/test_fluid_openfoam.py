"""The OpenFOAM side on real pimpleFoam runs of the flap's fluid case (small: a few windows).

Asserted: exact prescribed motion, bit-identical rollback (Euler and backward), serial vs
2 ranks force agreement, crash detection, bad-patch message, the socket framing, and that each
contract call is done when it returns (a window is written by its own accept; an abort leaves
the last accepted window on disk; calls out of order are refused by name)."""

from __future__ import annotations

import socket
import struct
import threading

import numpy as np
import pytest

from cases.checks import fluid as chk
from cases.perpendicular_flap.fluid_case import flap_fluid_case, motion_settings, write_flap_fluid
from fluid_openfoam.participant import ADAPTER_LIB, OpenFOAMParticipant
from coupler.participant import ParticipantError, Window
from fluid_openfoam.commands import PROTOCOL_VERSION
from fluid_openfoam.protocol import Link

pytestmark = pytest.mark.skipif(not ADAPTER_LIB.exists(), reason="adapter not built: run make setup")


@pytest.fixture(autouse=True)
def runs_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(chk, "RUNS", tmp_path)


def test_prescribed_motion_is_exact():
    d = write_flap_fluid(flap_fluid_case(dt=chk.DT, end_time=1.0), chk.case_dir("p"))
    r = chk.drive(OpenFOAMParticipant(d, two_d=True), 4, positions=True, write=False)
    assert max(r["errs"]) <= 1e-12
    # the flow pushes the flap downstream: positive drag every window
    assert np.all(r["forces"][:, 0] > 0)


@pytest.mark.parametrize("ddt", ["Euler", "backward"])
def test_rollback_is_bit_identical(ddt):
    kw = dict(dt=chk.DT, end_time=1.0, ddt=ddt, p_solver="PCG")   # GAMG: see check_rollback
    once = write_flap_fluid(flap_fluid_case(**kw), chk.case_dir("once"))
    a = chk.drive(OpenFOAMParticipant(once, two_d=True), 4)
    thrice = write_flap_fluid(flap_fluid_case(**kw), chk.case_dir("thrice"))
    b = chk.drive(OpenFOAMParticipant(thrice, two_d=True), 4, repeats=3)
    assert np.array_equal(a["forces"], b["forces"])
    assert chk.compare_runs(once, thrice) == 0.0


def test_two_ranks_match_serial():
    totals = {}
    for n in (1, 2):
        case = flap_fluid_case(dt=chk.DT, end_time=1.0, n_procs=n, tight=True, motion=motion_settings("uniform"))
        d = write_flap_fluid(case, chk.case_dir(f"np{n}"))
        totals[n] = chk.drive(OpenFOAMParticipant(d, two_d=True, n_procs=n), 2, write=False)["forces"]
    rel = np.linalg.norm(totals[2] - totals[1], axis=1) / np.linalg.norm(totals[1], axis=1)
    assert rel.max() <= 1e-8


def test_crash_is_reported_quickly():
    assert chk.check_crash() <= 5.0


def test_misspelt_patch_is_named_before_any_step():
    msg = chk.check_bad_patch()
    assert "unknown patch 'flapp'" in msg and "flap" in msg


def test_frames_round_trip():
    link = Link()                      # a Unix socket in a private directory
    arr = np.arange(12.0).reshape(4, 3)
    hello = f"CONNECT version={PROTOCOL_VERSION} token={link.token}".encode()

    def peer():
        c = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        c.connect(link.address[5:])
        c.sendall(struct.pack("<IIQ", 3, 1, len(hello)) + hello)   # admitted by its token
        data = b""
        while len(data) < 16 + 96 + 16 + 9:
            data += c.recv(4096)
        c.sendall(data)  # echo both frames back
        c.close()

    t = threading.Thread(target=peer)
    t.start()
    assert link.accept(timeout=5)["version"] == str(PROTOCOL_VERSION)
    link.send_array(arr)
    link.send_text("HELLO a=1")
    back = link.recv_array()
    word, kv = link.recv_text()
    t.join()
    link.close()
    assert np.array_equal(back, arr) and word == "HELLO" and kv == {"a": "1"}


def test_monitor_patch_total_equals_sum_of_face_forces():
    case = flap_fluid_case(dt=chk.DT, end_time=1.0, monitor_patches=("flap", "lowerWall"))
    d = write_flap_fluid(case, chk.case_dir("monitor"))
    p = OpenFOAMParticipant(d, two_d=True)
    x0 = p.start()["fluid-points"].points
    for n in (1, 2):
        w = Window(n, (n - 1) * chk.DT, chk.DT)
        p.solve_begin(w, {"Displacement": chk.bend(x0, n * chk.DT)})
        out = p.solve_end()
        p.accept(w)
    p.finish()
    total = out["Force"].sum(axis=0)
    assert np.allclose(p.monitor_forces["flap"], total, rtol=1e-12, atol=1e-12)
    # the floor carries the viscous drag of the channel flow: downstream
    assert p.monitor_forces["lowerWall"][0] > 0


def test_abort_writes_the_last_accepted_window():
    d = write_flap_fluid(flap_fluid_case(dt=chk.DT, end_time=1.0), chk.case_dir("abort"))
    p = OpenFOAMParticipant(d, two_d=True)
    x0 = p.start()["fluid-points"].points
    for n in (1, 2, 3):
        w = Window(n, (n - 1) * chk.DT, chk.DT)
        p.save_state()
        p.solve_begin(w, {"Displacement": chk.bend(x0, n * chk.DT)})
        p.solve_end()
        if n < 3:
            p.accept(w)
    p.abort("window 3 diverged")        # window 3 was solved but never accepted
    assert p.last_written is not None and float(p.last_written) == pytest.approx(0.02)
    assert (d / "0.02" / "U").exists() and not (d / "0.03").exists()


def started(tag: str) -> tuple[OpenFOAMParticipant, np.ndarray]:
    d = write_flap_fluid(flap_fluid_case(dt=chk.DT, end_time=1.0), chk.case_dir(tag))
    p = OpenFOAMParticipant(d, two_d=True)
    return p, p.start()["fluid-points"].points


def solve(p: OpenFOAMParticipant, x0: np.ndarray, w: Window) -> None:
    p.solve_begin(w, {"Displacement": chk.bend(x0, w.t_end)})
    p.solve_end()


def test_accept_writes_its_own_window():
    p, x0 = started("write")
    w = Window(1, 0.0, chk.DT, write=True)
    p.save_state()
    solve(p, x0, w)
    assert not (p.case_dir / "0.01").exists()      # solved, not yet accepted: nothing written
    p.accept(w)
    assert (p.case_dir / "0.01" / "U").exists()    # written before accept returned
    p.finish()


def test_abort_without_a_checkpoint_writes_nothing_unaccepted():
    p, x0 = started("abort_no_save")
    solve(p, x0, Window(1, 0.0, chk.DT))
    p.accept(Window(1, 0.0, chk.DT))
    solve(p, x0, Window(2, chk.DT, chk.DT))           # no save_state: cannot be undone
    p.abort("window 2 diverged")
    assert p.last_written is None and not (p.case_dir / "0.02").exists()


def test_restore_without_save_is_refused():
    p, x0 = started("no_save")
    solve(p, x0, Window(1, 0.0, chk.DT))
    with pytest.raises(ParticipantError, match="RESTORE without a SAVE"):
        p.restore_state()
