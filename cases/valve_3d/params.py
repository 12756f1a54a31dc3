"""Case data of the 3-D valve (seed 000 Table 1, section 3; SI units) and the pressure curve used.

Table 1: r = 12 mm, sinus depth 5.75 mm, sinus height 21 mm, commissural height 10.5 mm,
leaflet 200 um, eta_f = 4e-3 Pa s, rho_f = 1000 kg/m^3, G = 30 kPa (incompressible
neo-Hookean, Eq. 2). 1/6 of the valve: a 60-degree wedge between the symmetry plane (theta = 0,
through the middle of the leaflet) and the contact plane (theta = 60 deg, where neighbouring
leaflets meet). Rigid root (stented valve).

Root (``ROOTS``; the bench's ``--root``, default ``sinus``):
- ``sinus``: the sinus bulge of Table 1 behind (on the aortic side of) the leaflet. The wall is
  the surface rho = R_wall(theta, z) = r + b(theta, z) with
      b = d_s cos^2(pi theta / (2 theta_c)) sin^2(pi s),
      s = (z - z_a(theta)) / (h_s - z_a(theta))  for z_a(theta) <= z <= h_s, b = 0 elsewhere,
  d_s = 5.75 mm, h_s = 21 mm, z_a the leaflet attachment line below. So the bulge is deepest,
  d_s radially beyond r, on the symmetry plane at z = h_s / 2, spans z = 0 ... h_s there
  (from the valve base, where z_a(0) = 0), vanishes at the commissure / contact plane
  (theta = theta_c) with zero slope, and meets the cylinder tangentially (C1) at the
  attachment line (which stays on rho = r) and at z = h_s. The wall is mirror-symmetric
  across both planes (d b / d theta = 0 at theta = 0 and theta_c). The fluid mesh is built by
  mapping a straight-wedge mesh radially, x, y -> x, y (1 + b / r) (theta and z kept; planes
  and tags are preserved), with the pre-image mesh refined by 1 / (1 + b / r) so that the
  mapped cells keep the requested size (mesh.py). ``bulge_volume`` is the volume of the bulge
  (1/6 valve), int int (R_wall^2 - r^2) / 2 dtheta dz, by Gauss quadrature.
- ``straight``: no sinus bulge, a straight cylinder of radius r (the older setup).
Both: inflow conduit 20 mm, outflow conduit 30 mm beyond the commissures.

Reductions (stated, not hidden):
- leaflet mid-surface, stress-free and closed as in the seed (its Fig. 9(a)):
  z(rho, theta) = h_c - (h_c - z_a(theta)) rho / r with the attachment line
  z_a(theta) = h_c (theta / 60 deg)^2 from the base (theta = 0, z = 0) to the commissure
  (theta = 60 deg, z = h_c); the free edge lies in the contact plane at z = h_c; a small
  central hole rho < 0.05 r is left open (degenerate cells at the axis avoided);
- driving pressures (``PRESSURES``, the bench's ``--pressure``): ``three_lobe``
  (dp_three_lobe) and ``three_lobe_fitted`` (dp_three_lobe_fitted, the bench's default) below;
  the older ``sine`` (dp_sine): the seed's Fig. 6 curves are not tabulated, so the
  transvalvular difference p_lv - p_ao = DP sin(2 pi t / T_SYS) over one systole
  T_SYS = 0.3 s (opening half, then reversal that closes the valve), applied as an inlet
  traction with the outlet at p_ao = 0 (only the difference drives an incompressible flow);
  DP = 300 Pa gives peak velocities of the seed's order (Re = rho V r / eta ~ 900 at
  V = 0.3 m/s); 100 steps over systole as in the seed.
"""

import numpy as np

R = 0.012
H_C = 0.0105
T_LEAF = 200e-6
ETA = 4e-3
RHO = 1000.0
G = 30e3
THETA_C = np.pi / 3
Z_IN = -0.020
Z_OUT = H_C + 0.030
RHO0 = 0.05
DP = 300.0
T_SYS = 0.3
STEPS = 100
D_S = 0.00575
H_S = 0.021
ROOTS = ("sinus", "straight")

TAG_INLET, TAG_OUTLET, TAG_WALL, TAG_SYM, TAG_CONTACT = 1, 2, 3, 4, 5
TAG_CLAMP, TAG_LSYM = 1, 2


def dp_sine(t: float) -> float:
    """p_lv - p_ao [Pa], the sine curve (see module docstring)."""
    return DP * np.sin(2 * np.pi * t / T_SYS)


def z_attach(theta):
    return H_C * (theta / THETA_C) ** 2


def z_mid(rho, theta):
    return H_C - (H_C - z_attach(theta)) * rho / R


def sinus_bulge(theta, z):
    """b(theta, z) >= 0: how far the sinus wall lies radially beyond r (module docstring)."""
    theta = np.asarray(theta, dtype=float)
    z = np.asarray(z, dtype=float)
    za = z_attach(np.clip(theta, 0.0, THETA_C))
    s = (z - za) / (H_S - za)
    inside = (s > 0) & (s < 1) & (theta >= 0) & (theta <= THETA_C)
    b = D_S * np.cos(0.5 * np.pi * theta / THETA_C) ** 2 * np.sin(np.pi * s) ** 2
    return np.where(inside, b, 0.0)


def bulge_volume(n: int = 64) -> float:
    """Volume of the sinus bulge in the 1/6 wedge [m^3]: int_0^theta_c int_{z_a}^{h_s}
    (R_wall^2 - r^2) / 2 dz dtheta, with Gauss-Legendre quadrature (n x n points; the integrand
    is smooth, so n = 64 is exact to round-off)."""
    g, w = np.polynomial.legendre.leggauss(n)
    th = 0.5 * THETA_C * (g + 1)
    wt = 0.5 * THETA_C * w
    total = 0.0
    for ti, wi in zip(th, wt):
        za = z_attach(ti)
        z = za + 0.5 * (H_S - za) * (g + 1)
        b = sinus_bulge(np.full_like(z, ti), z)
        total += wi * 0.5 * (H_S - za) * np.sum(w * (R * b + 0.5 * b**2))
    return float(total)


# The seed's pressure curves (Fig. 6) are plotted, not tabulated. ``dp_three_lobe`` is a smooth
# stand-in built from what the text states (section 4): peak flow (V = 0.3 m/s, Re 900) at
# t = 0.065 s, complete opening at 0.0875 s, onset of flow reversal tau ~ 0.12 s after the peak
# flow (t ~ 0.185 s), then a reversed gradient that closes the valve quickly with a little
# backflow (Fig. 7(f), Fig. 8 frames at the end of systole). For a flow dominated by inertia
# (the conduits are long) the flow peaks where p_lv - p_ao changes sign and stops where the
# impulse of the decelerating lobe equals that of the accelerating one, hence three pieces:
#   0 < t < T_PEAK:      +DP_ACC sin(pi t / T_PEAK)                      (acceleration)
#   T_PEAK < t < T_REV:  -DP_DEC sin(pi (t - T_PEAK) / (T_REV - T_PEAK))  (deceleration)
#   T_REV < t < T_SYS:   -DP_CLOSE (1 - cos(pi (t - T_REV) / (T_SYS - T_REV))) / 2  (closing)
# DP_DEC = DP_ACC T_PEAK / (T_REV - T_PEAK) (equal impulses). DP_ACC = 500 Pa is scaled from
# the sine run (flow per unit pressure impulse ~6.6 ml/s per Pa s at the paper_size level) so that the
# peak flow is about V = 0.3 m/s over the valve area. DP_CLOSE = 400 Pa (about 3 mmHg) is a
# choice, not a seed value. Only the difference p_lv - p_ao is applied: with a rigid root and
# incompressible fluid and leaflet a uniform pressure level changes nothing.
T_PEAK = 0.065
T_REV = 0.185
DP_ACC = 500.0
DP_DEC = DP_ACC * T_PEAK / (T_REV - T_PEAK)
DP_CLOSE = 400.0


def dp_three_lobe(t: float, dp_close: float = DP_CLOSE) -> float:
    """p_lv - p_ao [Pa], the stand-in for the seed's Fig. 6 curves (see above); ``dp_close``
    is the closing ramp's end value (the bench's ``--dp-close``; it acts only after T_REV)."""
    if t <= T_PEAK:
        return DP_ACC * np.sin(np.pi * t / T_PEAK)
    if t <= T_REV:
        return -DP_DEC * np.sin(np.pi * (t - T_PEAK) / (T_REV - T_PEAK))
    s = min(1.0, (t - T_REV) / (T_SYS - T_REV))
    return -dp_close * 0.5 * (1.0 - np.cos(np.pi * s))


# Recalibration for the valve's resistance (``dp_three_lobe_fitted``). The run with dp_three_lobe reverses its
# flow at 0.138 s, not near T_REV: the valve resists the flow, so less than the decelerating
# impulse is needed to stop it. Lumped model of the 1/6 valve and its conduits (full-valve flow
# Q [m^3/s]): L dQ/dt + R Q = dp(t), Q(0) = 0, i.e. Q(t) = (1/L) int_0^t exp(-k (t - s)) dp(s) ds
# with k = R / L. The flow is zero again at T_REV if the two lobes' impulses, weighted with the
# column's memory exp(-k (T_REV - s)), are equal:
#   DP_DEC_RC = DP_ACC int_0^T_PEAK exp(-k (T_REV - s)) sin(pi s / T_PEAK) ds
#               / int_T_PEAK^T_REV exp(-k (T_REV - s)) sin(pi (s - T_PEAK) / (T_REV - T_PEAK)) ds
# (k = 0 gives back DP_DEC, the equal impulses). L and R are not chosen: they are the least
# squares fit of dp_n = L (Q_n - Q_{n-1}) / dt + R Q_n over the steps up to the first flow
# reversal of the default dp_three_lobe run (sinus root, 2 x 2 points per face, paper_size level),
# computed by ``python -m cases.valve_3d.calibrate build/bench/<that run>.json``.
# The accelerating lobe and the closing ramp are those of dp_three_lobe.
# Fitted to the default dp_three_lobe run with the sinus root (45 steps up to the reversal at
# t = 0.135 s; rms residual 33 Pa): L = 1.422e5 Pa s^2/m^3, R = 1.057e6 Pa s/m^3, so
# DP_DEC_RC = 134.4 Pa (DP_DEC = 270.8 Pa).
L_FIT = 1.42198507e5
R_FIT = 1.05716730e6


def dp_dec_for_reversal(L: float, R: float, n: int = 64) -> float:
    """DP_DEC_RC above (Gauss-Legendre quadrature, n points per lobe)."""
    k = R / L
    g, w = np.polynomial.legendre.leggauss(n)

    def lobe(a, b):
        s = a + 0.5 * (b - a) * (g + 1)
        return 0.5 * (b - a) * np.sum(w * np.exp(-k * (T_REV - s)) * np.sin(np.pi * (s - a) / (b - a)))
    return DP_ACC * lobe(0.0, T_PEAK) / lobe(T_PEAK, T_REV)


def dp_three_lobe_fitted(t: float, dp_close: float = DP_CLOSE) -> float:
    """dp_three_lobe with the decelerating lobe recalibrated for the valve's resistance (above)."""
    if T_PEAK < t <= T_REV:
        return -dp_dec_for_reversal(L_FIT, R_FIT) * np.sin(np.pi * (t - T_PEAK) / (T_REV - T_PEAK))
    return dp_three_lobe(t, dp_close)


def lumped_flow(dp_fun, L: float, R: float, t_end: float, n: int = 4000):
    """Q(t) of L dQ/dt + R Q = dp(t), Q(0) = 0 (backward Euler, n steps): times, flow."""
    t = np.linspace(0.0, t_end, n + 1)
    q = np.zeros(n + 1)
    h = t_end / n
    for i in range(1, n + 1):
        q[i] = (L * q[i - 1] + h * dp_fun(t[i])) / (L + h * R)
    return t, q


PRESSURES = {"sine": dp_sine, "three_lobe": dp_three_lobe, "three_lobe_fitted": dp_three_lobe_fitted}
PRESSURE_TEXT = {
    "sine": "p_lv - p_ao = 300 Pa sin(2 pi t / 0.3 s) (params.py)",
    "three_lobe": "p_lv - p_ao = dp_three_lobe(t): accelerating / decelerating / closing lobes built from "
                  "the seed's stated times (params.py), not digitised from its Fig. 6",
    "three_lobe_fitted": "dp_three_lobe with its decelerating lobe recalibrated for the valve's resistance: "
                         "lumped L dQ/dt + R Q = dp fitted to the dp_three_lobe run, Q(T_REV) = 0 (params.py)",
}

LEVELS = {
    # name: (fluid h near valve, far; leaflet cells radial, circumferential, through thickness)
    "paper_size": (0.0017, 0.0035, 8, 9, 1),     # about the seed's 20k fluid dofs
    "fine": (0.0013, 0.0030, 10, 12, 1),
}
