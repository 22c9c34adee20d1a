"""The fully developed moving bed with countercurrent gas (MODELS 5), written
from the equations in NumPy/SciPy, independently of granular's native
solver: the check and the baseline of benchmarks/moving_bed.

Problem (slot of half-width b, or pipe of radius b; x from the centre):
- solids shear stress, the pressure p uniform across the section,
  ``d(a tau)/dx = a (rho_s phi g - DP/L)``, a = 1 (slot) or x (pipe),
  tau(0) = 0;
- linear mu(I), ``tau/p = mu_0 + b_mu I`` where tau/p > mu_0, I = 0 (a
  rigid plug) below;
- dilatancy ``eps = eps_min + a_d I``, i.e. phi = phi_max - a_d I with
  phi_max = 1 - eps_min, held down to the loosest solid fraction
  phi_loosest (a state looser than that anywhere has no solution);
- Coulomb wall, ``tau(b) = mu_w p``, which fixes p;
- shear rate from I, ``gd = I sqrt(p/rho_s)/d``; velocity (down positive)
  ``u(x) = u_w + int_x^b gd``; the slip u_w from the solids flow rate, which
  is set by the Froude number as the mass-weighted mean velocity
  ``Q = rho_s Fr sqrt(g d) int phi dA``;
- gas: Ergun at the local porosity, ``DP/L = A U + B U^2``, U the
  superficial velocity relative to the solids, lab-frame flux
  q = U - eps u; bypass fraction (1/2) <|w - 1|> with w = q/<q>;
- fluidisation where ``(rho_s - rho_g)(1 - eps) g`` reaches DP/L.

The discretisation is the one granular.MovingBed reports on: the faces
``x_i = b tanh(s i/n)/tanh(s)`` (n cells graded towards the wall, s the
grading); the velocity on the faces and the flow rate by 5-point
Gauss-Legendre on each cell, split at the plug edge; the flow rate by
parts, ``Q = (2 or 2 pi)/g (u_w m(b) + int m gd dx)`` with m(x) = a tau + DP/L
int_0^x a, g times the mass inside x; the section means (mean solid fraction of the
Froude number, gas flow, bypass) by the trapezoidal rule on the faces.

How the stress is found is the one thing left open, two ways:
- ``method="exact"``: the linear laws make the stress equation linear in
  tau beyond the plug edge, so tau has a closed form there (slot:
  exponential; pipe: exponential over r); p by brentq on tau_w(p)/p = mu_w.
  No tolerance: this is the discretisation's own answer, the accuracy
  reference of the benchmark.
- ``method="ivp"``: what one writes without noticing the closed form, and
  what carries over to other laws: scipy.integrate.solve_ivp (DOP853, rtol
  the tolerance) from the plug edge, where tau = mu_0 p exactly, to the
  wall, inside brentq on p; the profile from its dense output. The SciPy
  baseline.

With a Coulomb wall the profile (p, phi, I) does not depend on the slip,
and the slip enters the flow rate linearly, so the fixed point between the
flow rate and the mean solid fraction closes in one pass: the profile is
found once and the slip follows in closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate, optimize

GAUSS_X, GAUSS_W = np.polynomial.legendre.leggauss(5)
EPS = np.finfo(float).eps


class NoSolution(RuntimeError):
    """No fully developed moving bed at these conditions; ``kind`` says
    why: "fluidised", "closure" (the wall layer would loosen past
    phi_loosest) or "out_of_reach" (the shear band alone carries more
    than the imposed solids flow: the slip would be negative)."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Bed:
    """Moving-bed parameters; defaults: thesis Table 5.1 solids and gas
    (MODELS 5), the Coulomb wall and the loosest packing granular.MovingBed
    uses (1.05 and 0.3)."""

    geometry: str = "slot"
    half_width: float = 0.02
    mu_w: float = 1.05
    cells: int = 400
    grading: float = 2.0
    d: float = 1e-3
    rho_s: float = 1000.0
    mu_0: float = 1.0
    b_mu: float = 2.0
    eps_min: float = 0.36
    dilatancy: float = 5.0
    phi_loosest: float = 0.3
    rho_g: float = 1.0
    eta_g: float = 1e-5
    g: float = 9.81

    @property
    def phi_max(self) -> float:
        return 1.0 - self.eps_min

    @property
    def slot(self) -> bool:
        return self.geometry == "slot"


def faces(bed: Bed) -> np.ndarray:
    xi = np.arange(bed.cells + 1) / bed.cells
    x = bed.half_width * np.tanh(bed.grading * xi) / math.tanh(bed.grading) if bed.grading > 0 else bed.half_width * xi
    x[0], x[-1] = 0.0, bed.half_width
    return x


def _phi(bed: Bed, s):
    """Solid fraction at the stress ratio s = tau/p (no cut: the search
    for p crosses loose states; the cut is checked on the answer)."""
    return bed.phi_max - bed.dilatancy * np.maximum(s - bed.mu_0, 0.0) / bed.b_mu


class _ExactStress:
    """tau(x) at pressure p: w0 c x in the plug (c = 1 slot, 1/2 pipe),
    closed form beyond its edge x_e, where with s = tau - mu_0 p and
    k = rho_s g a_d/(b_mu p) the equation reads s' = w0 - k s (slot) or
    (x s)' = x w0 - mu_0 p - k x s (pipe)."""

    def __init__(self, bed: Bed, G: float, p: float):
        self.bed, self.p = bed, p
        self.w0 = bed.rho_s * bed.g * bed.phi_max - G
        self.c = 1.0 if bed.slot else 0.5
        self.k = bed.rho_s * bed.g * bed.dilatancy / (bed.b_mu * p)
        self.edge = min(bed.half_width, bed.mu_0 * p / (self.w0 * self.c))

    def excess(self, x):
        """s = tau - mu_0 p beyond the edge (x >= edge)."""
        rho = np.asarray(x, dtype=float) - self.edge
        e = -np.expm1(-self.k * rho)  # 1 - exp(-k rho), no cancellation
        if self.bed.slot:
            return self.w0 / self.k * e
        mu0p = self.bed.mu_0 * self.p
        v = self.w0 / self.k**2 * (self.k * rho - e) + mu0p / self.k * e
        return v / np.asarray(x, dtype=float)

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        out = self.w0 * self.c * x
        beyond = x > self.edge
        if np.any(beyond):
            out = np.where(beyond, self.bed.mu_0 * self.p + self.excess(np.where(beyond, x, self.edge)), out)
        return out

    def wall(self) -> float:
        b = self.bed.half_width
        if self.edge >= b:
            return self.w0 * self.c * b
        return self.bed.mu_0 * self.p + float(self.excess(b))


class _IvpStress:
    """tau(x) at pressure p from solve_ivp beyond the plug edge."""

    def __init__(self, bed: Bed, G: float, p: float, rtol: float, dense: bool):
        self.bed, self.p = bed, p
        self.w0 = bed.rho_s * bed.g * bed.phi_max - G
        self.c = 1.0 if bed.slot else 0.5
        self.edge = min(bed.half_width, bed.mu_0 * p / (self.w0 * self.c))
        self.sol = None
        b = bed.half_width
        if self.edge >= b:
            self.tau_w = self.w0 * self.c * b
            return
        rg, mu0, bm, ad, phimax = bed.rho_s * bed.g, bed.mu_0, bed.b_mu, bed.dilatancy, bed.phi_max

        if bed.slot:

            def rhs(x, t):
                s = t[0] / p
                return [rg * (phimax - ad * max(s - mu0, 0.0) / bm) - G]
        else:

            def rhs(x, t):
                s = t[0] / p
                return [rg * (phimax - ad * max(s - mu0, 0.0) / bm) - G - t[0] / x]

        tau_e = mu0 * p
        sol = integrate.solve_ivp(
            rhs, (self.edge, b), [tau_e], method="DOP853", rtol=rtol, atol=rtol * tau_e, dense_output=dense
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp: {sol.message}")
        self.tau_w = float(sol.y[0, -1])
        self.sol = sol.sol if dense else None

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        out = self.w0 * self.c * x
        beyond = x > self.edge
        if np.any(beyond):
            out = out.copy()
            out[beyond] = self.sol(x[beyond])[0]
        return out

    def wall(self) -> float:
        return self.tau_w


def _stress(bed: Bed, G: float, p: float, method: str, rtol: float, dense: bool):
    if method == "exact":
        return _ExactStress(bed, G, p)
    if method == "ivp":
        return _IvpStress(bed, G, p, rtol, dense)
    raise ValueError(f"method = {method!r} is not one of ('exact', 'ivp')")


def wall_pressure(bed: Bed, G: float, method: str = "exact", rtol: float = 1e-12) -> float:
    """p from the Coulomb wall, tau_w(p) = mu_w p. At the answer the wall is
    the loosest point, at phi_w = phi(mu_w), so the weight carried per unit
    wall lies between the columns at phi_w and at phi_max: the bracket."""
    b, c = bed.half_width, (1.0 if bed.slot else 0.5)
    phi_w = float(_phi(bed, bed.mu_w))
    if phi_w < bed.phi_loosest:
        raise NoSolution(
            "closure",
            f"the wall friction {bed.mu_w} needs phi = {phi_w:.4g} at the wall, looser than "
            f"phi_loosest = {bed.phi_loosest}: the closure does not hold",
        )
    w_min = bed.rho_s * bed.g * phi_w - G
    if w_min <= 0.0:
        raise NoSolution("fluidised", f"DP/L = {G} Pa/m carries the whole weight of the wall layer: fluidised")
    w_max = bed.rho_s * bed.g * bed.phi_max - G
    hi = w_max * c * b / bed.mu_w
    if bed.mu_w <= bed.mu_0:
        return hi  # a rigid plug: tau/p <= mu_0 everywhere
    lo = w_min * c * b / bed.mu_w

    def F(p):
        return _stress(bed, G, p, method, rtol, False).wall() / p - bed.mu_w

    return optimize.brentq(F, lo, hi, xtol=1e-15 * hi, rtol=4 * EPS, maxiter=200)


def _cell_nodes(x: np.ndarray, edge: float):
    """Gauss nodes and weights on each cell's sheared part [max(x_i, edge),
    x_{i+1}] (the plug has no shear): the split at the plug edge."""
    lo = np.maximum(x[:-1], edge)
    hi = x[1:]
    h = np.where(hi > lo, 0.5 * (hi - lo), 0.0)
    mid = 0.5 * (hi + lo)
    nodes = mid[:, None] + h[:, None] * GAUSS_X[None, :]
    weights = h[:, None] * GAUSS_W[None, :]
    return nodes, weights


def _trapezoid(f: np.ndarray, x: np.ndarray) -> float:
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def solve(bed: Bed, froude: float, G: float, method: str = "exact", rtol: float = 1e-12) -> dict:
    """The moving bed at the solids Froude number ``froude`` and the gas
    pressure gradient ``G`` = DP/L [Pa/m]. Raises NoSolution where there is
    none. Fields on the faces x (centre to wall): tau, phi, eps, I, u
    (solids, down positive), U (gas, relative superficial), q (gas,
    lab-frame superficial), w (q over its mean); scalars p, slip,
    bypass, gas_flow, solids_flow, plug_edge, band (b - plug_edge),
    margin (smallest (rho_s - rho_g)(1 - eps) g / G), gas_reverses_at_centre
    (q <= 0 there: the bypass, an excess over the mean flux, means little
    as the mean flux goes to 0)."""
    if not (froude > 0 and G >= 0):
        raise ValueError(f"froude = {froude}, G = {G}: need froude > 0 and G >= 0")
    b = bed.half_width
    x = faces(bed)
    p = wall_pressure(bed, G, method, rtol)
    st = _stress(bed, G, p, method, rtol, True)
    scale = math.sqrt(p / bed.rho_s) / bed.d  # gd = I scale

    tau = st(x)
    phi = _phi(bed, tau / p)
    I = np.maximum(tau / p - bed.mu_0, 0.0) / bed.b_mu
    if phi.min() < bed.phi_loosest:
        raise NoSolution("closure", f"phi reaches {phi.min():.4g} < phi_loosest: the closure does not hold")

    nodes, wts = _cell_nodes(x, st.edge)
    tn = st(nodes.ravel()).reshape(nodes.shape)
    gd = np.maximum(tn / p - bed.mu_0, 0.0) / bed.b_mu * scale
    cell = np.sum(wts * gd, axis=1)
    u_shear = np.concatenate([np.cumsum(cell[::-1])[::-1], [0.0]])  # int_x^b gd

    # Weight inside x (per unit g): a tau + G int_0^x a.
    if bed.slot:
        m_n, m_b, factor, area_w = tn + G * nodes, st.wall() + G * b, 2.0, 2.0 * np.ones_like(x)
    else:
        m_n, m_b, factor, area_w = (
            nodes * tn + 0.5 * G * nodes**2,
            b * st.wall() + 0.5 * G * b * b,
            2.0 * math.pi,
            2.0 * math.pi * x,
        )
    moment = float(np.sum(wts * m_n * gd))
    area = _trapezoid(area_w, x)
    w_mean = froude * math.sqrt(bed.g * bed.d)
    Q = bed.rho_s * w_mean * _trapezoid(phi * area_w, x)
    slip = (Q * bed.g / factor - moment) / m_b
    if slip < 0.0:
        raise NoSolution(
            "out_of_reach", f"Fr_s = {froude}: the shear band alone carries more than the imposed solids flow"
        )
    u = slip + u_shear

    eps = 1.0 - phi
    margin = float(np.min((bed.rho_s - bed.rho_g) * (1.0 - eps) * bed.g) / G) if G > 0 else math.inf
    if margin <= 1.0:
        raise NoSolution("fluidised", f"DP/L = {G} Pa/m fluidises the bed (margin {margin:.4g})")
    A = 150.0 * bed.eta_g * (1.0 - eps) ** 2 / (eps**3 * bed.d**2)
    B = 1.75 * bed.rho_g * (1.0 - eps) / (eps**3 * bed.d)
    U = 2.0 * G / (A + np.sqrt(A * A + 4.0 * B * G))  # the positive root of A U + B U^2 = G
    q = U - eps * u
    gas_flow = _trapezoid(q * area_w, x)
    w = q / (gas_flow / area)
    bypass = 0.5 * _trapezoid(np.abs(w - 1.0) * area_w, x) / area
    return {
        "x": x,
        "tau": tau,
        "phi": phi,
        "eps": eps,
        "I": I,
        "u": u,
        "U": U,
        "q": q,
        "w": w,
        "p": p,
        "slip": slip,
        "bypass": bypass,
        "gas_flow": gas_flow,
        "solids_flow": Q,
        "plug_edge": st.edge,
        "band": b - st.edge,
        "margin": margin,
        "gas_reverses_at_centre": bool(q[0] <= 0.0),
    }


__all__ = ["Bed", "NoSolution", "faces", "solve", "wall_pressure"]
