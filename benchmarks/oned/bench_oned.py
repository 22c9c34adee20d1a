"""1D fully developed mu(I) flows: granular's scenes against the same
problems written with SciPy, at equal accuracy, measured in one run.

    python benchmarks/oned/bench_oned.py [--quick] [--cells 200]

(--quick: fewer repeats, a sanity run that writes nothing.)

Cases (glass beads, Table 2.1 mu(I)): VerticalChute, slot and pipe of
half-width 0.02 m (40 d), with Coulomb (28 deg), no-slip, Navier (lambda = d)
and saturating wall-law walls at one mean velocity (slot 80 kg/(m s), pipe
rho pi R^2 times the same mean velocity); InclinedChute, H = 20 d at 25 deg,
no-slip base with z0 = 0 (Bagnold) and Navier base (lambda = d) with z0 = d;
VerticalChute(model="phi_closure"), the slot above with Coulomb (28 deg) and
no-slip walls at 80 kg/(m s) (phi_max 0.83, phi_min 0.75); ShearCellProfile
(MODELS 7) of the shear-cell beads (mu_s 0.38, mu_2 0.64, I_0 0.279
assumed), W = 10 d, H = 45 d, V = 0.1 m/s: regime A, saturating sidewall
friction mu_w = 0.5 v/(0.01 + v) at 500 Pa, and regime B, frictionless
sidewalls at 50 Pa. granular: scene.solve() on `cells` cells (graded for
the chutes, uniform for the shear cell; the whole Result: profile, fields
and diagnostics).

SciPy, as a user would write the problem without the package: the inverted
mu(I), I(mu) = I_0 (mu - mu_s)/(mu_2 - mu), in plain Python;
u(y) = u_w + int_y^b gd(tau(s)/p) ds by scipy.integrate.quad over each
interval between the output points (the package's faces), split at the plug
edge; the flow rate from one quad of the moment int w(y) gd dy (integration
by parts); for no-slip, Navier and wall-law walls scipy.optimize.brentq on
log p for the imposed flow rate (the wall law inverted in closed form).
Compressible chute: dtau/dy = rho_p g phi(tau/p) by scipy.integrate.solve_ivp
(DOP853, rtol = tol, from the edge of the dense plug, where tau is exact),
brentq on p for tau_w = mu_w p (Coulomb) or on log p for the flow rate (no
slip), quad on its dense output for the velocity and the flow rate. Shear
cell: (sigma_zx, u) shot upwards by solve_ivp (DOP853, rtol = tol) with
sigma_zz exact, brentq on the bottom shear stress until u(H) = 0 (an
overshooting shot stops where u reaches 0, giving a miss continuous in
the stress), u on the output points from a last shot.

NumPy, for scale: the package's own method written in vectorised NumPy
(5-point Gauss-Legendre on the same cells, split at the plug edge, the same
brentq on log p): no tolerance to tune, its error is the package's. It
shows how much of granular's time is the Python side of solve() (the
Result with its provenance and diagnostics) rather than the native solve.

Accuracy: all against a reference. Vertical chute: closed form for every
wall (mu* = a y in both geometries, so int y^k gd dy are elementary; p from
brentq at round-off on the closed-form flow rate), itself checked against
the package at 20000 cells. Incline: Bagnold's profile for z0 = 0, the
package at 20000 cells for z0 = d (checked against 40000 cells).
Compressible chute and shear cell: the package at 100 times the cells
(checked against 200 times; the grids are nested, so the coarse faces are
read without interpolation). Error: max over the output points
|u - u_ref| / max |u_ref|; the error of the scalar unknown, |p/p_ref - 1|
(the bottom shear stress for the shear cell), is reported too. The new
rows have no NumPy column. SciPy's tolerance (quad epsrel, solve_ivp rtol
down to its floor 100 eps; brentq at
its floor, xtol = 1e-15 on log p, rtol = 4 eps: a few more iterations of a
superlinear method) runs from 1e-3 down to quad's floor 50 eps (quad warns
where it cannot verify the tightest ones: the error is measured instead, the
warnings are silenced); the loosest one whose error
is no larger than the package's at `cells` cells is timed (errors below
50 eps = 1.1e-14, round-off of the measurement, count as equal). Where
none reaches it, the most accurate is timed and the row is flagged (SciPy
is then timed at a lower accuracy than the package). quad's 21-point
Gauss-Kronrod rule per interval is at round-off for these smooth integrands,
so SciPy's time hardly depends on the tolerance.

Granular temperature (MODELS 2.5): VerticalChute(model="granular_temperature")
in a no-slip slot (silo material, b = 50 d, alpha = 0.95, theta_w = 1) and
ShearCellProfile(model="granular_temperature") of regime A (assumed Eyring
constants), against scipy.integrate.solve_bvp on the same BVP (theta, its
flux, u, and sigma_zx for the cell) from the uniform guess the package
starts from; InclinedChute(model="yield_stress") (dem_yield_stress, H = 20 d,
z0 = d, 25.5 deg, insulated) against solve_bvp on (T, its flux, u) with the
unregularised law; references: the package at 100 times the cells. Where
solve_bvp finds no solution at any tolerance the row says so (not timed).

Writes benchmarks/results/oned.json. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy import integrate, optimize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import best_time, write  # noqa: E402

import granular  # noqa: E402
from granular import rheology as rh  # noqa: E402

BEADS = granular.materials.get("glass_beads")
MU_S, MU_2, I0, D, RHO_P = BEADS.mu_s, BEADS.mu_2, BEADS.I_0, BEADS.d, BEADS.rho_p
K = MU_2 - MU_S
PHI, G = 0.6, 9.81
RHO = RHO_P * PHI
B, MU_W, LAMBDA = 0.02, math.tan(math.radians(28.0)), 1.0 * D
LAW = dict(mu_inf=0.55, c=0.2, zeta=0.5)
MEAN_U = 80.0 / (RHO * 2 * B)
FLOW = {"slot": 80.0, "pipe": RHO * math.pi * B**2 * MEAN_U}
H, ANGLE = 20 * D, 25.0
TOLS = [10.0**-k for k in range(3, 14)] + [1.2e-14]  # quad refuses epsrel < 50 eps
EPS4 = 4 * np.finfo(float).eps
RTOL_IVP = 100 * np.finfo(float).eps  # solve_ivp's floor
PHI_MAX, PHI_MIN = BEADS.phi_max, BEADS.phi_min
SC = granular.materials.get("glass_beads_shear_cell").replace(mu_s=0.38, mu_2=0.64, I_0=0.279)  # mu(I) assumed
SC_H, SC_W, SC_V, SC_K = 45 * SC.d, 10 * SC.d, 0.1, 1.0
SC_SIDEWALL = dict(mu_inf=0.5, c=0.01, zeta=1.0)
SC_REGIMES = {"A": (500.0, True), "B": (50.0, False)}  # top pressure [Pa], sidewall friction
REFINE, CHECK = 100, 200  # reference and its check: the package on REFINE and CHECK times the cells
# Granular temperature (MODELS 2.5): the silo material of thesis Table 3.1 in
# a slot of half-width 50 d at alpha = mu p / (rho g b) = 0.95 with the wall at
# theta = 1 m^2/s^2; the shear cell above (sidewall law, 500 Pa) with assumed
# Eyring constants, moving wall at theta = 1, insulated top.
SILO = granular.materials.get("silo_hopper")
TC_B, TC_THETA_W = 0.05, 1.0
TC_P = 0.95 * SILO.temperature["rho"] * G * TC_B / SILO.temperature["mu"]
SC_TEMPERATURE = {"rho": RHO, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.4}
BVP_TOLS = [10.0**-k for k in range(3, 11)]
FLOOR = 50 * np.finfo(float).eps  # round-off of the error itself: below it, errors are equal


def law_slip(target, p):
    """Slip velocity of the saturating wall law mu_w = mu_inf (v/(c + v))^zeta,
    v = u_w / sqrt(p/rho_p), at wall stress ratio ``target``."""
    r = (target / LAW["mu_inf"]) ** (1.0 / LAW["zeta"])
    return math.inf if r >= 1.0 else LAW["c"] * r / (1.0 - r) * math.sqrt(p / RHO_P)


def slip_velocity(wall, tau_w, p, gd_w):
    if wall == "navier":
        return LAMBDA * gd_w
    return law_slip(tau_w / p, p) if wall == "law" else 0.0


def pressure_from_flow(flow_of, tau_w, Q, xtol):
    """brentq on log p between the largest stress ratio mu_2 (the flow rate
    diverges) and the plug (mu_s: only slip is left)."""
    f = lambda lp: flow_of(math.exp(lp)) / Q - 1.0  # noqa: E731
    edge, step = math.log(tau_w / MU_2), 1e-2
    hi = math.log(tau_w / MU_S)
    while f(hi) > 0:
        hi += 1.0
    while f(edge + step) < 0:  # approach the singular edge until the flow rate exceeds Q
        step /= 10.0
        if step < 1e-12:
            raise ValueError(f"flow rate {Q} out of reach")
    lo = edge + step
    return math.exp(optimize.brentq(f, lo, hi, xtol=xtol, rtol=EPS4))


# ---------------------------------------------------------------- closed form
def h(n, r):
    """-log(1 - r) - sum_{j<=n} r^j/j: int_0^X x^n/(K - x) dx = K^n h(n, X/K)."""
    return -math.log1p(-r) - sum(r**j / j for j in range(1, n + 1))


def closed_form_vertical(geometry, wall, faces, Q):
    c = 1.0 if geometry == "slot" else 0.5
    tau_w = RHO * G * c * B

    def parts(p):
        a, S = c * RHO * G / p, I0 * math.sqrt(p / RHO_P) / D
        X = max(a * B - MU_S, 0.0)
        J = [0.0] + [K**n * h(n, X / K) for n in (1, 2, 3)]
        if geometry == "slot":
            shear = 2 * RHO * S / a**2 * (J[2] + MU_S * J[1])
        else:
            shear = 2 * math.pi * RHO * S / (2 * a**3) * (J[3] + 2 * MU_S * J[2] + MU_S**2 * J[1])
        return a, S, shear, S * X / (K - X)

    area = 2 * B if geometry == "slot" else math.pi * B**2
    if wall == "coulomb":
        p = tau_w / MU_W
        u_w = (Q - parts(p)[2]) / (RHO * area)
    else:

        def flow_of(p):
            _, _, shear, gd_w = parts(p)
            return shear + RHO * area * slip_velocity(wall, tau_w, p, gd_w)

        p = pressure_from_flow(flow_of, tau_w, Q, 1e-300)
        u_w = slip_velocity(wall, tau_w, p, parts(p)[3])
    a, S, _, _ = parts(p)
    X_w = a * B - MU_S
    u = [u_w + S / a * K * (h(1, X_w / K) - h(1, max(a * y - MU_S, 0.0) / K)) for y in faces]
    return p, np.array(u)


def bagnold(z):
    t = math.tan(math.radians(ANGLE))
    I = I0 * (t - MU_S) / (MU_2 - t)
    return 2.0 / 3.0 * I / D * math.sqrt(PHI * G * math.cos(math.radians(ANGLE))) * (H**1.5 - (H - z) ** 1.5)


# ---------------------------------------------------------------- SciPy
def scipy_vertical(geometry, wall, faces, Q, tol):
    c = 1.0 if geometry == "slot" else 0.5
    tau_w, area = RHO * G * c * B, (2 * B if geometry == "slot" else math.pi * B**2)

    def gd(y, p):
        mu = c * RHO * G * y / p
        return I0 * (mu - MU_S) / (MU_2 - mu) * math.sqrt(p / RHO_P) / D if mu > MU_S else 0.0

    def shear_flux(p):  # 2 rho int w gd dy, w = y (slot) or pi y^2 (pipe)
        ys = min(B, MU_S * p / (c * RHO * G))
        if geometry == "slot":
            return 2 * RHO * integrate.quad(lambda y: y * gd(y, p), ys, B, epsabs=0, epsrel=tol, limit=200)[0]
        return math.pi * RHO * integrate.quad(lambda y: y * y * gd(y, p), ys, B, epsabs=0, epsrel=tol, limit=200)[0]

    if wall == "coulomb":
        p = tau_w / MU_W
        u_w = (Q - shear_flux(p)) / (RHO * area)
    else:
        p = pressure_from_flow(
            lambda p: shear_flux(p) + RHO * area * slip_velocity(wall, tau_w, p, gd(B, p)), tau_w, Q, 1e-15
        )
        u_w = slip_velocity(wall, tau_w, p, gd(B, p))
    ys = MU_S * p / (c * RHO * G)
    pieces = [
        integrate.quad(gd, max(lo, ys), hi, args=(p,), epsabs=0, epsrel=tol, limit=200)[0] if hi > ys else 0.0
        for lo, hi in zip(faces[:-1], faces[1:])
    ]
    return p, u_w + np.r_[np.cumsum(pieces[::-1])[::-1], 0.0]


def scipy_incline(z0, slip_length, faces, tol):
    th = math.radians(ANGLE)
    t = math.tan(th)

    def gd(z):
        p = RHO * G * math.cos(th) * (H - z + z0)
        if p <= 0:
            return 0.0
        mu = RHO * G * math.sin(th) * (H - z) / p
        return I0 * (mu - MU_S) / (MU_2 - mu) * math.sqrt(p / RHO_P) / D if mu > MU_S else 0.0

    plug = H - MU_S * z0 / (t - MU_S) if z0 > 0 else H
    pieces = [
        integrate.quad(gd, lo, min(hi, plug), epsabs=0, epsrel=tol, limit=200)[0] if lo < plug else 0.0
        for lo, hi in zip(faces[:-1], faces[1:])
    ]
    return None, slip_length * gd(0.0) + np.r_[0.0, np.cumsum(pieces)]


def inertial(mu, mu_s=MU_S, mu_2=MU_2, i0=I0):
    return i0 * (mu - mu_s) / (mu_2 - mu) if mu > mu_s else 0.0


def phi_of(mu):
    """phi_max - (phi_max - phi_min) I(mu), held at phi_min where the closure
    fails (I > 1 or mu >= mu_2; such a p is rejected)."""
    return PHI_MIN if mu >= MU_2 else max(PHI_MAX - (PHI_MAX - PHI_MIN) * inertial(mu), PHI_MIN)


def scipy_phi_closure(wall, faces, Q, tol):
    """Slot, phi = phi_max - (phi_max - phi_min) I(tau/p): the plug is dense
    (tau = rho_p phi_max g y up to y_s), solve_ivp beyond; p by brentq on
    tau_w/p = mu_w (Coulomb) or on the flow rate (no slip)."""
    rtol = max(tol, RTOL_IVP)

    def column(p):
        ys = min(B, MU_S * p / (RHO_P * PHI_MAX * G))
        rhs = lambda y, t: [RHO_P * G * phi_of(t[0] / p)]  # noqa: E731
        sol = (
            integrate.solve_ivp(
                rhs, (ys, B), [MU_S * p], method="DOP853", rtol=rtol, atol=rtol * MU_S * p, dense_output=True
            )
            if ys < B
            else None
        )
        tau = lambda y: RHO_P * PHI_MAX * G * y if y <= ys or sol is None else sol.sol(y)[0]  # noqa: E731
        tau_w = tau(B)
        return ys, tau, tau_w, tau_w / p < MU_2 and inertial(tau_w / p) <= 1.0  # closure valid

    def gd(y, tau, p):
        return inertial(tau(y) / p) * math.sqrt(p / RHO_P) / D

    def shear_flux(p, ys, tau):  # 2/g int tau gd dy (the inner mass weights the shear rate)
        return 2 / G * integrate.quad(lambda y: tau(y) * gd(y, tau, p), ys, B, epsabs=0, epsrel=tol, limit=200)[0]

    if wall == "coulomb":

        def F(p):
            _, _, tau_w, ok = column(p)
            return tau_w / p - MU_W if ok else 1.0

        p = optimize.brentq(F, RHO_P * PHI_MIN * G * B / MU_W, RHO_P * PHI_MAX * G * B / MU_W, xtol=1e-300, rtol=EPS4)
        ys, tau, tau_w, _ = column(p)
        u_w = (Q - shear_flux(p, ys, tau)) / (2 * tau_w / G)
    else:

        def f(lp):
            p = math.exp(lp)
            ys, tau, _, ok = column(p)
            return shear_flux(p, ys, tau) / Q - 1.0 if ok else 1e3

        lo = math.log(RHO_P * PHI_MIN * G * B / MU_2) + 1e-12  # wall ratio >= mu_2: beyond the closure
        hi = math.log(RHO_P * PHI_MAX * G * B / MU_S) + 1e-9  # a plug: no flow
        p = math.exp(optimize.brentq(f, lo, hi, xtol=1e-15, rtol=EPS4))
        ys, tau, _, _ = column(p)
        u_w = 0.0
    pieces = [
        integrate.quad(gd, max(lo, ys), hi, args=(tau, p), epsabs=0, epsrel=tol, limit=200)[0] if hi > ys else 0.0
        for lo, hi in zip(faces[:-1], faces[1:])
    ]
    return p, u_w + np.r_[np.cumsum(pieces[::-1])[::-1], 0.0]


def scipy_shear_cell(P, friction, faces, tol):
    """(sigma_zx, u) shot upwards from the bottom wall by solve_ivp,
    sigma_zz = P + rho g (H - z) exact; brentq on the bottom shear stress
    until u(H) = 0. Events stop an overshooting shot where u reaches 0
    (before the shear rate, diverging under the top near the edge, costs
    steps) or where the ratio reaches mu_2."""
    rho, mu_s, mu_2, rtol = SC.rho_p * PHI, SC.mu_s, SC.mu_2, max(tol, RTOL_IVP)
    top = mu_2 * (1.0 - 1e-12)

    def szz(z):
        return P + rho * G * (SC_H - z)

    def rhs(z, s):
        sz = szz(z)
        gd = inertial(min(max(s[0], 0.0) / sz, top), mu_s, mu_2, SC.I_0) * math.sqrt(sz / SC.rho_p) / SC.d
        wall = 0.0
        if friction and s[1] != 0.0:  # past the root u < 0: the friction continues with |u|
            sn = SC_K * sz
            v = abs(s[1]) / math.sqrt(sn / SC.rho_p)
            wall = SC_SIDEWALL["mu_inf"] * (v / (SC_SIDEWALL["c"] + v)) ** SC_SIDEWALL["zeta"] * sn
        return [-2.0 / SC_W * wall, -gd]

    def edge(z, s):
        return s[0] / szz(z) - top

    def overshot(z, s):
        return s[1]

    edge.terminal = overshot.terminal = True
    overshot.direction = -1

    def shoot(S, t_eval=None, events=(edge, overshot)):
        return integrate.solve_ivp(
            rhs,
            (0.0, SC_H),
            [S, SC_V],
            method="DOP853",
            rtol=rtol,
            atol=[rtol * mu_s * P, rtol * SC_V],
            events=events,
            t_eval=t_eval,
        )

    def miss(S):  # u(H), or -V (H - z_0)/H if u reaches 0 at z_0 < H: continuous and falling in S
        sol = shoot(S)
        return sol.y[1, -1] if sol.status == 0 else -SC_V * (SC_H - sol.t[-1]) / SC_H

    S = optimize.brentq(miss, 0.0, top * szz(0.0), xtol=1e-300, rtol=EPS4)
    return S, shoot(S, faces, ()).y[1]  # the root: through to the top


# ---------------------------------------------------------------- NumPy
XG, WG = np.polynomial.legendre.leggauss(5)


def gauss_cells(f, lo, hi):
    """5-point Gauss-Legendre integrals of the vectorised f over each [lo, hi]
    and the nodes, in one NumPy pass."""
    half = 0.5 * (hi - lo)
    x = (0.5 * (hi + lo))[:, None] + half[:, None] * XG
    fx = f(x)
    return (fx @ WG) * half, x, fx, half


def numpy_vertical(geometry, wall, faces, Q):
    c = 1.0 if geometry == "slot" else 0.5
    tau_w, area = RHO * G * c * B, (2 * B if geometry == "slot" else math.pi * B**2)

    def gd(y, p):
        mu = c * RHO * G * y / p
        return np.where(mu > MU_S, I0 * (mu - MU_S) / (MU_2 - mu), 0.0) * math.sqrt(p / RHO_P) / D

    def profile(p):
        ys = min(B, MU_S * p / (c * RHO * G))
        pieces, y, g, half = gauss_cells(lambda y: gd(y, p), np.maximum(faces[:-1], ys), np.maximum(faces[1:], ys))
        w = y if geometry == "slot" else 0.5 * y * y
        shear = (2 * RHO if geometry == "slot" else 2 * math.pi * RHO) * (((w * g) @ WG) @ half)
        return pieces, shear, float(gd(B, p))

    if wall == "coulomb":
        p = tau_w / MU_W
        pieces, shear, _ = profile(p)
        u_w = (Q - shear) / (RHO * area)
    else:

        def flow_of(p):
            _, shear, gd_w = profile(p)
            return shear + RHO * area * slip_velocity(wall, tau_w, p, gd_w)

        p = pressure_from_flow(flow_of, tau_w, Q, 1e-15)
        pieces, _, gd_w = profile(p)
        u_w = slip_velocity(wall, tau_w, p, gd_w)
    return p, u_w + np.r_[np.cumsum(pieces[::-1])[::-1], 0.0]


def numpy_incline(z0, slip_length, faces):
    th = math.radians(ANGLE)
    t = math.tan(th)

    def gd(z):
        p = RHO * G * math.cos(th) * (H - z + z0)
        mu = np.divide(RHO * G * math.sin(th) * (H - z), p, out=np.zeros_like(z), where=p > 0)
        return np.where(mu > MU_S, I0 * (mu - MU_S) / (MU_2 - mu), 0.0) * np.sqrt(np.maximum(p, 0) / RHO_P) / D

    plug = H - MU_S * z0 / (t - MU_S) if z0 > 0 else H
    pieces = gauss_cells(gd, np.minimum(faces[:-1], plug), np.minimum(faces[1:], plug))[0]
    return None, slip_length * float(gd(np.zeros(1))[0]) + np.r_[0.0, np.cumsum(pieces)]


def eyring(material):
    hot = material.temperature["rho"] * material.d**2 * material.temperature["eta_0"]
    return material.eyring(rh.Regularization(eta_max=1e12 * hot))


def scipy_temperature_chute(faces, tol):
    """theta' = q/k, q' = -(tau/eta)(tau - mu p), u' = -tau/eta on [0, b]
    with q(0) = 0, theta(b) = theta_w, u(b) = 0 by solve_bvp from a uniform
    guess on the output points."""
    ey = eyring(SILO)
    k, mu, rho = float(ey.conductivity()), ey.mu, ey.rho
    faces = np.asarray(faces)

    def rhs(y, Y):
        tau = rho * G * y
        gd = tau / ey.viscosity(np.maximum(Y[0], 1e-9))
        return np.vstack([Y[1] / k, -gd * (tau - mu * TC_P), -gd])

    def bc(a, b):
        return np.array([a[1], b[0] - TC_THETA_W, b[2]])

    guess = np.vstack([np.full(faces.size, TC_THETA_W), np.zeros(faces.size), np.zeros(faces.size)])
    sol = integrate.solve_bvp(rhs, bc, faces, guess, tol=tol, bc_tol=tol, max_nodes=200000)
    if not sol.success:
        return None, np.full(faces.size, np.inf)
    return None, sol.sol(faces)[2]


def scipy_temperature_shear_cell(faces, tol):
    """(theta, q, u, sigma_zx) on [0, H]: theta' = q/k,
    q' = -gd (sigma - mu szz), u' = -gd, sigma' = -(2/W) mu_w(v, I) K szz,
    gd = sigma/eta(theta); theta(0) = 1, q(H) = 0, u(0) = V, u(H) = 0, by
    solve_bvp from a uniform guess (theta = 1, linear u, the sigma that
    carries it) on the output points."""
    ey = eyring(SC.replace(temperature=SC_TEMPERATURE))
    k, mu, rho = float(ey.conductivity()), ey.mu, ey.rho
    law = rh.SaturatingWallFriction(**SC_SIDEWALL)
    faces = np.asarray(faces)
    P = SC_REGIMES["A"][0]

    def rhs(z, Y):
        theta, q, u, sig = Y
        szz = P + rho * G * (SC_H - z)
        gd = sig / ey.viscosity(np.maximum(theta, 1e-9))
        wn = SC_K * szz
        v = np.abs(u) / np.sqrt(wn / RHO_P)
        I = np.abs(gd) * SC.d / np.sqrt(szz / RHO_P)
        mu_w = np.sign(u) * law.friction(v, I)
        return np.vstack([q / k, -gd * (sig - mu * szz), -gd, -(2 / SC_W) * mu_w * wn])

    def bc(a, b):
        return np.array([a[0] - 1.0, b[1], a[2] - SC_V, b[2]])

    tau0 = float(ey.viscosity(1.0)) * SC_V / SC_H
    guess = np.vstack([np.ones(faces.size), np.zeros(faces.size), SC_V * (1 - faces / SC_H), np.full(faces.size, tau0)])
    sol = integrate.solve_bvp(rhs, bc, faces, guess, tol=tol, bc_tol=tol, max_nodes=200000)
    if not sol.success:
        return None, np.full(faces.size, np.inf)
    return float(sol.sol(0.0)[3]), sol.sol(faces)[2]


YS = granular.materials.get("dem_yield_stress")
YS_H, YS_Z0, YS_ANGLE = 0.02, 1e-3, 25.5


def scipy_yield_stress(faces, tol):
    """(T, F = k dT/dz, u) on [0, H]: T' = F/k, F' = -(tau gd - mu p gd T/(T + T_floor)),
    u' = gd, with gd = sqrt((tau - mu_y p)+ / (rho d^2 10 (T/(g d))^-1.75)) and
    k = k_0 rho d^2 sqrt(gd^2 + gd_min^2); F(0) = F(H) = 0 (insulated), u(0) = 0;
    by solve_bvp from the package's default uniform guess T = 0.1 g d."""
    d, rho = YS.d, YS.rho_p * PHI
    mu_y, mu = YS.yield_stress["mu_y"], YS.yield_stress["mu"]
    th = math.radians(YS_ANGLE)
    gd_min, T_floor = 1e-6 * math.sqrt(G / d), 1e-8 * G * d
    faces = np.asarray(faces)

    def rates(z, T):
        tau = rho * G * math.sin(th) * (YS_H - z)
        p = rho * G * math.cos(th) * (YS_H - z + YS_Z0)
        with np.errstate(over="ignore"):  # T -> 0 in the plug: f -> inf, gd -> 0
            f = 10.0 * (np.maximum(T, 1e-300) / (G * d)) ** -1.75
        gd = np.sqrt(np.maximum(tau - mu_y * p, 0.0) / (rho * d * d * f))
        return tau, p, gd

    def rhs(z, Y):
        T, F, u = Y
        tau, p, gd = rates(z, T)
        k = rho * d * d * np.hypot(gd, gd_min)
        return np.vstack([F / k, -(tau * gd - mu * p * gd * T / (T + T_floor)), gd])

    def bc(a, b):
        return np.array([a[1], b[1], a[2]])

    guess = np.vstack([np.full(faces.size, 0.1 * G * d), np.zeros(faces.size), np.zeros(faces.size)])
    sol = integrate.solve_bvp(rhs, bc, faces, guess, tol=tol, bc_tol=tol, max_nodes=200000)
    if not sol.success:
        return None, np.full(faces.size, np.inf)
    return None, sol.sol(faces)[2]


# ---------------------------------------------------------------- cases
def cases(cells, only=""):
    return {name: c for name, c in _cases(cells).items() if only in name}


def _cases(cells):
    law = rh.SaturatingWallFriction(**LAW)
    out = {}
    for geometry in ("slot", "pipe"):
        for wall in ("coulomb", "no_slip", "navier", "law"):

            def make(n, geometry=geometry, wall=wall):
                return granular.VerticalChute(
                    BEADS,
                    half_width=B,
                    geometry=geometry,
                    wall=law if wall == "law" else wall,
                    wall_friction=MU_W,
                    slip_length_factor=LAMBDA / D,
                    solid_fraction=PHI,
                    cells=n,
                )

            Q = FLOW[geometry]
            out[f"VerticalChute {geometry}, {wall}"] = dict(
                package=lambda chute, Q=Q: chute.solve(flow_rate=Q),
                make=make,
                scipy=lambda faces, tol, g=geometry, w=wall, Q=Q: scipy_vertical(g, w, faces, Q, tol),
                numpy=lambda faces, g=geometry, w=wall, Q=Q: numpy_vertical(g, w, faces, Q),
                reference=lambda faces, g=geometry, w=wall, Q=Q: closed_form_vertical(g, w, faces, Q),
                reference_name="closed form",
                grid="y",
            )
    for base, z0, lam in (("no_slip", 0.0, 0.0), ("navier", D, LAMBDA)):

        def make(n, base=base, z0=z0):
            return granular.InclinedChute(
                BEADS,
                depth=H,
                angle=ANGLE,
                z0=z0,
                base=base,
                slip_length_factor=LAMBDA / D,
                solid_fraction=PHI,
                cells=n,
            )

        fine = None if z0 == 0 else make(20000).solve()
        out[f"InclinedChute {base}, z0 = {z0 / D:g} d"] = dict(
            package=lambda chute: chute.solve(),
            make=make,
            scipy=lambda faces, tol, z0=z0, lam=lam: scipy_incline(z0, lam, faces, tol),
            numpy=lambda faces, z0=z0, lam=lam: numpy_incline(z0, lam, faces),
            reference=(lambda faces: (None, bagnold(np.asarray(faces))))
            if z0 == 0
            else (lambda faces, fine=fine: (None, np.interp(faces, fine["z"], fine["u"]))),
            reference_name="Bagnold" if z0 == 0 else "granular, 20000 cells",
            grid="z",
            fine=fine,
        )
    for wall in ("coulomb", "no_slip"):

        def make(n, wall=wall):
            return granular.VerticalChute(
                BEADS, half_width=B, model="phi_closure", wall=wall, wall_friction=MU_W, cells=n
            )

        out[f"VerticalChute phi_closure slot, {wall}"] = dict(
            package=lambda chute: chute.solve(flow_rate=FLOW["slot"]),
            make=make,
            scipy=lambda faces, tol, w=wall: scipy_phi_closure(w, faces, FLOW["slot"], tol),
            numpy=None,
            grid="y",
            **refined(make, cells, lambda chute: chute.solve(flow_rate=FLOW["slot"]), "y", "pressure"),
        )
    sidewall = rh.SaturatingWallFriction(**SC_SIDEWALL)
    for regime, (P, friction) in SC_REGIMES.items():

        def make(n, P=P, friction=friction):
            return granular.ShearCellProfile(
                SC,
                height=SC_H,
                gap=SC_W,
                velocity=SC_V,
                pressure=P,
                sidewall=sidewall if friction else None,
                lateral_ratio=SC_K,
                solid_fraction=PHI,
                cells=n,
            )

        out[f"ShearCellProfile regime {regime}"] = dict(
            package=lambda cell: cell.solve(),
            make=make,
            scipy=lambda faces, tol, P=P, friction=friction: scipy_shear_cell(P, friction, faces, tol),
            numpy=None,
            grid="z",
            **refined(make, cells, lambda cell: cell.solve(), "z", "bottom_shear_stress"),
        )

    def make_tc(n):
        return granular.VerticalChute(
            SILO, half_width=TC_B, model="granular_temperature", wall="no_slip", wall_temperature=TC_THETA_W, cells=n
        )

    out["VerticalChute granular_temperature slot, no_slip"] = dict(
        package=lambda chute: chute.solve(pressure=TC_P),
        make=make_tc,
        scipy=scipy_temperature_chute,
        numpy=None,
        tols=BVP_TOLS,
        grid="y",
        **refined(make_tc, cells, lambda chute: chute.solve(pressure=TC_P), "y", "flow_rate"),
    )
    warm = SC.replace(temperature=SC_TEMPERATURE)

    def make_tsc(n):
        return granular.ShearCellProfile(
            warm,
            height=SC_H,
            gap=SC_W,
            velocity=SC_V,
            pressure=SC_REGIMES["A"][0],
            sidewall=sidewall,
            lateral_ratio=SC_K,
            model="granular_temperature",
            cells=n,
        )

    def make_ys(n):
        return granular.InclinedChute(YS, depth=YS_H, angle=YS_ANGLE, z0=YS_Z0, model="yield_stress", cells=n)

    out["InclinedChute yield_stress, insulated"] = dict(
        package=lambda chute: chute.solve(),
        make=make_ys,
        scipy=scipy_yield_stress,
        numpy=None,
        tols=BVP_TOLS,
        grid="z",
        **refined(make_ys, cells, lambda chute: chute.solve(), "z", "surface_velocity"),
    )
    out["ShearCellProfile granular_temperature A"] = dict(
        package=lambda cell: cell.solve(),
        make=make_tsc,
        scipy=scipy_temperature_shear_cell,
        numpy=None,
        tols=BVP_TOLS,
        grid="z",
        **refined(make_tsc, cells, lambda cell: cell.solve(), "z", "bottom_shear_stress"),
    )
    return out


def refined(make, cells, solve, grid, scalar):
    """The package on REFINE times the cells as the reference, read on the
    coarse faces (the grids are nested: every REFINE-th face is a coarse
    one), and on CHECK times them to check it. The fine solve runs on first
    use (only the cases run pay for it)."""
    cache = {}

    def reference(faces):
        if "fine" not in cache:
            cache["fine"] = solve(make(REFINE * cells))
        fine = cache["fine"]
        # nested: the same faces (to an ulp: z_k = k H/n is rounded differently)
        assert np.max(np.abs(fine[grid][::REFINE] - faces)) <= 4 * np.finfo(float).eps * faces[-1]
        return fine.diagnostics[scalar], fine["u"][::REFINE]

    return dict(
        reference=reference,
        reference_name=f"granular, {REFINE * cells} cells",
        scalar=scalar,
        check_cells=CHECK * cells,
    )


def errors(p, u, p_ref, u_ref):
    eu = float(np.max(np.abs(u - u_ref)) / np.max(np.abs(u_ref)))
    return eu, (None if p is None else abs(p / p_ref - 1.0))


def timed(fn, repeat):
    t0 = time.perf_counter()
    fn()
    once = time.perf_counter() - t0
    return best_time(fn, repeat, number=max(1, int(0.1 / max(once, 1e-6))))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="3 repeats, writes nothing")
    ap.add_argument("--only", default="", help="run the cases whose name contains this (writes nothing)")
    args = ap.parse_args()
    repeat = 3 if args.quick else args.repeat
    warnings.filterwarnings("ignore", category=integrate.IntegrationWarning)
    rows = {}
    print(f"{'':40s} {'granular':>18s} {'SciPy (quad, solve_ivp) + brentq':>31s} {'NumPy Gauss-5':>24s}")
    print(
        f"{'case':40s} {'[1/s]':>9s} {'error':>8s} {'[1/s]':>8s} {'error':>8s} {'tol':>7s} {'ratio':>6s} "
        f"{'[1/s]':>8s} {'error':>8s} {'ratio':>6s}  reference (its check)"
    )
    for name, c in cases(args.cells, args.only).items():
        chute = c["make"](args.cells)
        r = c["package"](chute)
        faces = r[c["grid"]]
        scalar = c.get("scalar", "pressure")  # the scalar unknown: pressure, or the bottom shear stress
        p_pkg = r.diagnostics.get(scalar)
        if c.get("tols") is not None and scalar == "flow_rate":
            p_pkg = None  # solve_bvp gives the profile; its flow rate is not compared
        p_ref, u_ref = c["reference"](faces)
        err_pkg, perr_pkg = errors(p_pkg, r["u"], p_ref, u_ref)
        # The reference against an independent one: the package at 20000
        # cells, or at 40000 where the reference is the package at 20000,
        # or at CHECK times the cells where it is the package at REFINE
        # times them (nested grids: np.interp reads the coarse faces exactly).
        n_check = c.get("check_cells", 40000 if c.get("fine") is not None else 20000)
        finer = c["package"](c["make"](n_check))
        check, pcheck = errors(
            None if p_ref is None else finer.diagnostics.get(scalar),
            np.interp(faces, finer[c["grid"]], finer["u"]),
            p_ref,
            u_ref,
        )
        check_name = f"granular, {n_check} cells"
        ladder = []
        for tol in c.get("tols", TOLS):
            p, u = c["scipy"](faces, tol)
            ladder.append((tol, *errors(p, u, p_ref, u_ref)))
        ok = [row for row in ladder if row[1] <= max(err_pkg, FLOOR)]
        matched = bool(ok)
        tol, err_sp, perr_sp = ok[0] if matched else min(ladder, key=lambda row: row[1])
        t_pkg = timed(lambda: c["package"](chute), repeat)
        if not math.isfinite(err_sp):
            # SciPy found no solution at any tolerance: nothing to time.
            rows[name] = {
                "cells": args.cells,
                "granular_solves_per_s": 1 / t_pkg,
                "granular_error": err_pkg,
                f"granular_{scalar}_error": perr_pkg,
                "scipy_failed": True,
                "scipy_note": "solve_bvp did not converge from the uniform guess at any tolerance",
                "reference": c["reference_name"],
                "reference_check": {"against": check_name, "difference": check},
            }
            print(
                f"{name:40s} {1 / t_pkg:9.0f} {err_pkg:8.1e}   SciPy solve_bvp: no solution from the uniform "
                f"guess at any tolerance  {c['reference_name']} ({check:.0e})"
            )
            continue
        t_sp = timed(lambda: c["scipy"](faces, tol), repeat)
        if c["numpy"] is not None:
            err_np, perr_np = errors(*c["numpy"](faces), p_ref, u_ref)
            t_np = timed(lambda: c["numpy"](faces), repeat)
            np_row = {
                "numpy_gauss5_solves_per_s": 1 / t_np,
                "numpy_gauss5_error": err_np,
                f"numpy_gauss5_{scalar}_error": perr_np,
                "ratio_granular_over_numpy_gauss5": t_np / t_pkg,
            }
            np_text = f"{1 / t_np:8.0f} {err_np:8.1e} {t_np / t_pkg:6.2f}"
        else:  # no NumPy version of the method (RK4 tables, shooting)
            np_row, np_text = {}, f"{'-':>8s} {'-':>8s} {'-':>6s}"
        rows[name] = {
            "cells": args.cells,
            "granular_solves_per_s": 1 / t_pkg,
            "granular_error": err_pkg,
            f"granular_{scalar}_error": perr_pkg,
            "scipy_solves_per_s": 1 / t_sp,
            "scipy_error": err_sp,
            f"scipy_{scalar}_error": perr_sp,
            "scipy_tolerance": tol,
            "accuracy_matched": matched,
            "ratio_granular_over_scipy": t_sp / t_pkg,
            **np_row,
            "reference": c["reference_name"],
            "reference_check": {
                "against": check_name,
                "difference": check,
                **({} if pcheck is None else {f"{scalar}_difference": pcheck}),
            },
            "scipy_tolerance_ladder": [{"tol": a, "error": e, f"{scalar}_error": pe} for a, e, pe in ladder],
        }
        flag = "" if matched else "  (SciPy not as accurate: its best)"
        print(
            f"{name:40s} {1 / t_pkg:9.0f} {err_pkg:8.1e} {1 / t_sp:8.0f} {err_sp:8.1e} {tol:7.0e} "
            f"{t_sp / t_pkg:6.1f} {np_text}  {c['reference_name']} ({check:.0e}){flag}"
        )
    if args.quick or args.only:
        return
    path = write(
        "oned",
        {
            "cells": args.cells,
            "repeat": repeat,
            "threads": 1,
            "note": "solves per second on one core; error = max |u - u_ref| / max |u_ref| over the "
            "output points; ratio > 1 means granular is faster; SciPy timed at the loosest "
            "tolerance of its ladder with error <= max(granular's, 50 eps) (or its best, "
            "flagged); numpy_gauss5 is granular's method in vectorised NumPy",
            "cases": rows,
        },
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
