"""1-D flexible tube: the classic partitioned-FSI test bed (docs/references.md, section 3).

Fluid (:class:`TubeFluid`): quasi-1-D incompressible flow in a tube of length L,

    continuity   da/dt + d(a u)/dx = 0
    momentum     d(a u)/dt + d(a u^2)/dx + (a / rho_f) dp/dx = 0,

discretised as in Degroote's tube test cases (Degroote, Bruggeman, Haelterman & Vierendeels,
Comput. Struct. 86 (2008) 2224-2234; Degroote, Bathe & Vierendeels, Comput. Struct. 87 (2009)
793): cell-centred finite volumes, backward Euler in time (``time_scheme = "euler"``) or BDF2
(``"bdf2"``: d(phi)/dt ~ (3 phi^{n+1} - 4 phi^n + phi^{n-1}) / (2 dt), backward Euler in the
first window; Hairer & Wanner, Solving ODEs II, section III.1), central face averages, first-
order upwind convection, and a pressure-stabilisation term alpha (p_{i+1} - 2 p_i + p_{i-1}) in
continuity with alpha = a0 / (rho_f (|u0| + dx/dt_s)) that removes odd-even pressure decoupling;
dt_s is the window size (Degroote's choice) unless ``stabilisation_dt`` fixes it: then the
spatial operator does not change with dt, which a time-convergence study needs (with dt_s = dt
the stabilisation is itself an O(dt) change of the equations).
The inlet pulse is a step of ``pulse_duration`` (``pulse_shape = "step"``) or the smooth
p_inlet sin^2(pi t / T) on [0, T] (``"sine2"``, continuous with its first derivative).
Boundary conditions through ghost cells: prescribed pressure at inlet (pulse) and outlet (0),
zero-gradient velocity and area. The nonlinear system in (u, p) is solved per time step by
Newton with a banded Jacobian from coloured finite differences (3 cell colours x 2 unknowns).

Wall (:class:`TubeWall`): independent rings (no axial coupling), the nonlinear Hookean tube law
of docs/references.md section 3,  a = a0 (2 / (2 - p / (rho_f c0^2)))^2  <=>  p = 2 rho_f c0^2 (1 - r0/r),
with the Moens-Korteweg speed c0 = sqrt(E h / (2 rho_f r0)), optionally with wall inertia
(the "dynamic variant"):  rho_s h r'' + 2 rho_f c0^2 (1 - r0 / r) = p, integrated by backward
Euler (``time_scheme = "euler"``: r' and r'' by backward differences) or by Newmark's average
acceleration (``"newmark"``, beta 1/4, gamma 1/2: second order, no numerical damping; Newmark,
J. Eng. Mech. Div. ASCE 85 (1959) 67-94), the equation held at the window's end, where the
fluid's BDF2 holds its equations too: both sides exchange data of the same instant t_{n+1}.

Restart (coupler/resume.py, NumpyRestart): at every write window each side writes its accepted
state (fluid: u, p, a and the previous window's u, a for BDF2;
wall: r, v, and the acceleration for Newmark) to ``<run_dir>/restart/<name>/<window>.npz``; a resumed run
reads it back before ``start()`` and goes on bit-identically (the Newton iterations start from
the accepted state, as they do in an uninterrupted run).

Interface: both sides use one mesh of the cell centres (x_i, 0, 0). Data: ``pressure``
(n, 1) in Pa (fluid -> wall) and ``displacement`` (n, 1), the radial wall displacement r - r0
in m (wall -> fluid).

Gauss-Seidel coupling of this pair is unstable (the added mass of the fluid exceeds the wall's
for the low axial modes): mode j of the interface residual is amplified by about
(2 rho_f / (r0 k_j^2)) / (rho_s h + stiffness dt^2), k_j = j pi / L (a dt-dependent number of
unstable modes), which is what the coupling-algorithm checks exercise.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded

from ..participant import InterfaceMesh, Participant, ParticipantError, Window
from ..resume import NumpyRestart

TUBE_DEFAULTS = {
    "length": 0.05,        # m
    "radius": 0.005,       # m, r0 (d = 0.01)
    "thickness": 0.001,    # m, h
    "young": 3.0e5,        # Pa, E
    "rho_f": 1000.0,       # kg/m^3
    "n_cells": 100,
}


TUBE_UNITS = {"length": "length", "radius": "length", "thickness": "length", "young": "pressure", "rho_f": "density"}


def wave_speed(young, thickness, rho_f, radius) -> float:
    """Moens-Korteweg c0 = sqrt(E h / (2 rho_f r0))."""
    return math.sqrt(young * thickness / (2.0 * rho_f * radius))


def check_choices(who: str, params: dict, choices: dict) -> None:
    """A clear error naming the key when a parameter is not one of its choices."""
    for key, allowed in choices.items():
        if params[key] not in allowed:
            raise ValueError(f"{who}: {key} = {params[key]!r} is not one of: {', '.join(allowed)}")


def cell_centres(length: float, n: int) -> np.ndarray:
    dx = length / n
    return (np.arange(n) + 0.5) * dx


class TubeFluid(NumpyRestart, Participant):
    """Quasi-1-D incompressible tube flow; reads ``displacement``, writes ``pressure``."""

    DEFAULTS = {
        **TUBE_DEFAULTS,
        "u0": 0.0,                 # initial (and stabilisation reference) velocity, m/s
        "p_inlet": 1333.2,         # Pa, pulse amplitude
        "pulse_duration": 3.0e-3,  # s
        "p_outlet": 0.0,           # Pa
        "newton_tol": 1e-12,       # on max |du|/c0 and |dp|/(rho_f c0^2)
        "newton_max": 30,
        "warm_start": True,        # Newton starts from the previous iterate of the window
        "time_scheme": "euler",    # euler | bdf2
        "pulse_shape": "step",     # step | sine2
        "stabilisation_dt": 0.0,   # s; 0: the window size (see the module docstring)
    }
    UNITS = {**TUBE_UNITS, "u0": "velocity", "p_inlet": "pressure", "pulse_duration": "time", "p_outlet": "pressure",
             "stabilisation_dt": "time"}
    CHOICES = {"time_scheme": ("euler", "bdf2"), "pulse_shape": ("step", "sine2")}
    components = {"pressure": 1}
    reads = {"displacement": "tube"}
    writes = {"pressure": "tube"}

    def __init__(self, name: str = "fluid", **params):
        super().__init__()
        unknown = set(params) - set(self.DEFAULTS)
        if unknown:
            raise TypeError(f"TubeFluid: unknown parameters {sorted(unknown)}")
        self.name = name
        self.p = {**self.DEFAULTS, **params}
        P = self.p
        check_choices("TubeFluid", P, self.CHOICES)
        if float(P["stabilisation_dt"]) < 0.0:
            raise ValueError(f"TubeFluid: stabilisation_dt must be >= 0, got {P['stabilisation_dt']!r}")
        self.n = int(P["n_cells"])
        self.L, self.r0, self.rho = float(P["length"]), float(P["radius"]), float(P["rho_f"])
        self.dx = self.L / self.n
        self.a0 = math.pi * self.r0**2
        self.c0 = wave_speed(P["young"], P["thickness"], self.rho, self.r0)
        self.newton_iterations = 0
        self.solves = 0

    def inlet_pressure(self, t: float) -> float:
        T = float(self.p["pulse_duration"])
        if t > T + 1e-12:
            return 0.0
        if self.p["pulse_shape"] == "sine2":
            return float(self.p["p_inlet"]) * math.sin(math.pi * min(t, T) / T) ** 2
        return float(self.p["p_inlet"])

    def start(self):
        n = self.n
        self.u_old = np.full(n, float(self.p["u0"]))
        self.p_old = np.zeros(n)
        self.a_old = np.full(n, self.a0)
        self.u_old2, self.a_old2 = self.u_old.copy(), self.a_old.copy()   # window n - 1 (BDF2)
        self.steps = 0                                                    # accepted windows
        self.u, self.pr, self.a = self.u_old.copy(), self.p_old.copy(), self.a_old.copy()
        self._guess = (self.u.copy(), self.pr.copy())
        self._ckpt = None
        self.apply_restart()
        pts = np.column_stack([cell_centres(self.L, n), np.zeros(n), np.zeros(n)])
        return {"tube": InterfaceMesh("tube", pts)}

    def restart_state(self) -> dict:
        """The accepted state (the next Newton solve starts from it) and the counters."""
        return {"u": self.u_old, "p": self.p_old, "a": self.a_old, "u2": self.u_old2, "a2": self.a_old2,
                "counts": np.array([self.newton_iterations, self.solves, self.steps])}

    def set_restart_state(self, state: dict) -> None:
        self.u_old, self.p_old, self.a_old = (np.array(state[k], float) for k in ("u", "p", "a"))
        self.u_old2 = np.array(state["u2"], float) if "u2" in state else self.u_old.copy()
        self.a_old2 = np.array(state["a2"], float) if "a2" in state else self.a_old.copy()
        counts = [int(c) for c in state["counts"]]
        self.newton_iterations, self.solves = counts[:2]
        self.steps = counts[2] if len(counts) > 2 else 1      # a restart file of before BDF2
        self.u, self.pr, self.a = self.u_old.copy(), self.p_old.copy(), self.a_old.copy()
        self._guess = (self.u.copy(), self.pr.copy())

    # -- discretisation -----------------------------------------------------------------------
    def _bdf(self) -> tuple[float, float, float]:
        """Coefficients (c0, c1, c2) of dphi/dt ~ (c0 phi^{n+1} - c1 phi^n + c2 phi^{n-1}) / dt:
        BDF2 (3/2, 2, 1/2) after the first window, else backward Euler (1, 1, 0)."""
        if self.p["time_scheme"] == "bdf2" and self.steps >= 1:
            return 1.5, 2.0, 0.5
        return 1.0, 1.0, 0.0

    def _residual(self, u, p, a, p_in, p_out, dt, fluxes=False):
        """Residuals (continuity, momentum) per cell; u, p may be (n,) or (n, m) (batched).
        With ``fluxes``, also the n + 1 face volume fluxes Q (m^3/s, inlet face first)."""
        rho, dx = self.rho, self.dx
        dt_s = float(self.p["stabilisation_dt"]) or dt
        alpha = self.a0 / (rho * (abs(float(self.p["u0"])) + dx / dt_s))
        b0, b1, b2 = self._bdf()
        ue = np.concatenate([u[:1], u, u[-1:]])
        pe = np.concatenate([2.0 * p_in - p[:1], p, 2.0 * p_out - p[-1:]])
        ae = np.concatenate([a[:1], a, a[-1:]])
        if u.ndim == 2:
            ae = ae[:, None]
            a_c, a_o, u_o = a[:, None], self.a_old[:, None], self.u_old[:, None]
            a_o2, u_o2 = self.a_old2[:, None], self.u_old2[:, None]
        else:
            a_c, a_o, u_o, a_o2, u_o2 = a, self.a_old, self.u_old, self.a_old2, self.u_old2
        af = 0.5 * (ae[:-1] + ae[1:])
        uf = 0.5 * (ue[:-1] + ue[1:])
        q = af * uf + alpha * (pe[:-1] - pe[1:])
        uup = np.where(q >= 0.0, ue[:-1], ue[1:])
        pf = 0.5 * (pe[:-1] + pe[1:])
        rc = dx / dt * (b0 * a_c - b1 * a_o + b2 * a_o2) + q[1:] - q[:-1]
        rm = (dx / dt * (b0 * a_c * u - b1 * a_o * u_o + b2 * a_o2 * u_o2) + q[1:] * uup[1:] - q[:-1] * uup[:-1]
              + a_c * (pf[1:] - pf[:-1]) / rho)
        return (rc, rm, q) if fluxes else (rc, rm)

    def _jacobian_banded(self, u, p, a, p_in, p_out, dt, rc0, rm0):
        """Banded Jacobian (l = u = 3) of the interleaved system [rc_i, rm_i] in [u_i, p_i],
        by coloured forward differences: cells j = c mod 3 are perturbed together."""
        n = self.n
        hu = 1e-7 * max(self.c0 * 1e-2, float(np.abs(u).max()))
        hp = 1e-7 * max(self.rho * self.c0**2 * 1e-2, float(np.abs(p).max()))
        U = np.repeat(u[:, None], 6, axis=1)
        Pm = np.repeat(p[:, None], 6, axis=1)
        cells = np.arange(n)
        for c in range(3):
            U[cells % 3 == c, c] += hu
            Pm[cells % 3 == c, 3 + c] += hp
        rc, rm = self._residual(U, Pm, a, p_in, p_out, dt)
        drc = (rc - rc0[:, None]) / np.array([hu] * 3 + [hp] * 3)
        drm = (rm - rm0[:, None]) / np.array([hu] * 3 + [hp] * 3)
        ab = np.zeros((7, 2 * n))
        for i_off in (-1, 0, 1):
            j = cells + i_off                      # perturbed cell influencing row cell i
            ok = (j >= 0) & (j < n)
            i, j = cells[ok], j[ok]
            col = j % 3
            for var in (0, 1):                     # 0: u_j, 1: p_j
                cj = 2 * j + var
                k = col + 3 * var
                for eq, d in ((0, drc), (1, drm)):
                    ri = 2 * i + eq
                    ab[3 + ri - cj, cj] = d[i, k]
        return ab

    def solve(self, window: Window, inputs):
        disp = np.asarray(inputs["displacement"], float).reshape(self.n)
        r = self.r0 + disp
        if not np.all(np.isfinite(r)) or np.any(r <= 0.0):
            raise ParticipantError(f"{self.name}: non-physical wall radius in window {window.index}")
        a = math.pi * r**2
        dt, p_in, p_out = window.dt, self.inlet_pressure(window.t_end), float(self.p["p_outlet"])
        if self.p["warm_start"]:
            u, p = (g.copy() for g in self._guess)
        else:
            u, p = self.u_old.copy(), self.p_old.copy()
        us, ps = self.c0, self.rho * self.c0**2
        for it in range(int(self.p["newton_max"])):
            rc, rm = self._residual(u, p, a, p_in, p_out, dt)
            ab = self._jacobian_banded(u, p, a, p_in, p_out, dt, rc, rm)
            rhs = np.empty(2 * self.n)
            rhs[0::2], rhs[1::2] = -rc, -rm
            dz = solve_banded((3, 3), ab, rhs, check_finite=False)
            u += dz[0::2]
            p += dz[1::2]
            self.newton_iterations += 1
            if not (np.all(np.isfinite(u)) and np.all(np.isfinite(p))):
                break
            if max(np.abs(dz[0::2]).max() / us, np.abs(dz[1::2]).max() / ps) < float(self.p["newton_tol"]):
                break
        else:
            raise ParticipantError(f"{self.name}: Newton did not converge in window {window.index}")
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(p))):
            raise ParticipantError(f"{self.name}: Newton diverged (non-finite) in window {window.index}")
        self.solves += 1
        self.u, self.pr, self.a = u, p, a
        self._guess = (u.copy(), p.copy())
        return {"pressure": p[:, None].copy()}

    # -- checkpoints --------------------------------------------------------------------------
    def save_state(self):
        self._ckpt = (self.u_old.copy(), self.p_old.copy(), self.a_old.copy(), self.u_old2.copy(),
                      self.a_old2.copy(), self.steps)

    def restore_state(self):
        if self._ckpt is None:
            raise ParticipantError(f"{self.name}: restore_state() without save_state()")
        *arrays, self.steps = self._ckpt
        self.u_old, self.p_old, self.a_old, self.u_old2, self.a_old2 = (c.copy() for c in arrays)

    def accept(self, window: Window):
        self.u_old2, self.a_old2 = self.u_old, self.a_old
        self.u_old, self.p_old, self.a_old = self.u.copy(), self.pr.copy(), self.a.copy()
        self.steps += 1
        self.write_restart(window)

    # -- diagnostics --------------------------------------------------------------------------
    def volume(self) -> float:
        """Fluid volume of the last accepted window (m^3)."""
        return float(self.a_old.sum() * self.dx)

    def end_fluxes(self, window: Window) -> tuple[float, float]:
        """Volume fluxes (m^3/s) through the inlet and outlet faces of the last solve."""
        *_, q = self._residual(self.u, self.pr, self.a, self.inlet_pressure(window.t_end),
                               float(self.p["p_outlet"]), window.dt, fluxes=True)
        return float(q[0]), float(q[-1])


class TubeWall(NumpyRestart, Participant):
    """Ring-model wall; reads ``pressure``, writes ``displacement`` (radial, m)."""

    DEFAULTS = {**TUBE_DEFAULTS, "rho_s": 0.0,  # rho_s > 0: dynamic variant with wall inertia
                "time_scheme": "euler"}         # euler | newmark (average acceleration)
    UNITS = {**TUBE_UNITS, "rho_s": "density"}
    CHOICES = {"time_scheme": ("euler", "newmark")}
    components = {"displacement": 1}
    reads = {"pressure": "tube"}
    writes = {"displacement": "tube"}

    def __init__(self, name: str = "wall", **params):
        super().__init__()
        unknown = set(params) - set(self.DEFAULTS)
        if unknown:
            raise TypeError(f"TubeWall: unknown parameters {sorted(unknown)}")
        self.name = name
        self.p = {**self.DEFAULTS, **params}
        P = self.p
        check_choices("TubeWall", P, self.CHOICES)
        self.n = int(P["n_cells"])
        self.r0, self.rho = float(P["radius"]), float(P["rho_f"])
        self.c0 = wave_speed(P["young"], P["thickness"], self.rho, self.r0)
        self.mass = float(P["rho_s"]) * float(P["thickness"])  # kg/m^2

    def start(self):
        n = self.n
        self.r_old = np.full(n, self.r0)
        self.v_old = np.zeros(n)
        self.acc_old = np.zeros(n)       # at rest in equilibrium with p = 0: r'' = 0
        self.r, self.v, self.acc = self.r_old.copy(), self.v_old.copy(), self.acc_old.copy()
        self._ckpt = None
        self.apply_restart()
        pts = np.column_stack([cell_centres(float(self.p["length"]), n), np.zeros(n), np.zeros(n)])
        return {"tube": InterfaceMesh("tube", pts)}

    def restart_state(self) -> dict:
        """The accepted ring radii, velocities and accelerations (the next solve starts from them)."""
        return {"r": self.r_old, "v": self.v_old, "acc": self.acc_old}

    def set_restart_state(self, state: dict) -> None:
        self.r_old, self.v_old = np.array(state["r"], float), np.array(state["v"], float)
        self.acc_old = np.array(state["acc"], float) if "acc" in state else np.zeros(self.n)
        self.r, self.v, self.acc = self.r_old.copy(), self.v_old.copy(), self.acc_old.copy()

    def solve(self, window: Window, inputs):
        p = np.asarray(inputs["pressure"], float).reshape(self.n)
        k = 2.0 * self.rho * self.c0**2
        if self.mass == 0.0:
            s = 1.0 - p / k
            if np.any(s <= 0.0) or not np.all(np.isfinite(s)):
                raise ParticipantError(f"{self.name}: pressure beyond the tube law's range in window {window.index}")
            r = self.r0 / s
            self.r, self.v, self.acc = r, (r - self.r_old) / window.dt, np.zeros(self.n)
        elif self.p["time_scheme"] == "newmark":
            self._newmark(p, k, window)
        else:
            self._euler(p, k, window)
        return {"displacement": (self.r - self.r0)[:, None]}

    def _ring_newton(self, c2: float, inertia, p, k: float, window: Window) -> np.ndarray:
        """r solving  c2 (r - inertia) + k (1 - r0 / r) = p  per ring, by Newton from the last iterate."""
        r = self.r.copy()
        for _ in range(50):
            f = c2 * (r - inertia) + k * (1.0 - self.r0 / r) - p
            dr = -f / (c2 + k * self.r0 / r**2)
            r += dr
            if np.abs(dr).max() <= 1e-14 * self.r0:
                break
        if not np.all(np.isfinite(r)) or np.any(r <= 0):
            raise ParticipantError(f"{self.name}: ring equation diverged in window {window.index}")
        return r

    def _euler(self, p, k: float, window: Window) -> None:
        """Backward Euler: m (r - r_n - dt v_n) / dt^2 + k (1 - r0/r) = p, v = (r - r_n) / dt."""
        dt = window.dt
        r = self._ring_newton(self.mass / dt**2, self.r_old + dt * self.v_old, p, k, window)
        self.r, self.v = r, (r - self.r_old) / dt
        self.acc = (self.v - self.v_old) / dt

    def _newmark(self, p, k: float, window: Window) -> None:
        """Newmark average acceleration (beta 1/4, gamma 1/2): r = r_n + dt v_n + dt^2/4 (a_n + a),
        v = v_n + dt/2 (a_n + a), with m a + k (1 - r0/r) = p at t_{n+1}; so
        4 m / dt^2 (r - r_n - dt v_n - dt^2/4 a_n) + k (1 - r0/r) = p."""
        dt = window.dt
        pred = self.r_old + dt * self.v_old + 0.25 * dt**2 * self.acc_old
        r = self._ring_newton(4.0 * self.mass / dt**2, pred, p, k, window)
        self.acc = 4.0 / dt**2 * (r - pred)
        self.v = self.v_old + 0.5 * dt * (self.acc_old + self.acc)
        self.r = r

    def save_state(self):
        self._ckpt = (self.r_old.copy(), self.v_old.copy(), self.acc_old.copy())

    def restore_state(self):
        if self._ckpt is None:
            raise ParticipantError(f"{self.name}: restore_state() without save_state()")
        self.r_old, self.v_old, self.acc_old = (c.copy() for c in self._ckpt)

    def accept(self, window: Window):
        self.r_old, self.v_old, self.acc_old = self.r.copy(), self.v.copy(), self.acc.copy()
        self.write_restart(window)
