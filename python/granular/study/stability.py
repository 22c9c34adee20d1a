"""Where incompressible mu(I) fails: transient linearised runs about uniform
simple shear, their dispersion relation and stability maps (MODELS 2.8).

Setup (Barker, Schaeffer, Bohorquez & Gray, J. Fluid Mech. 2015). Base
state: simple shear u = gd0 y, uniform pressure p0, inertial number I0, no
gravity. Perturbations (u', v', p') obey the incompressible momentum
equations linearised about it, with the mu(I) stress linearised in both the
strain rate and the pressure::

    rho (du'/dt + gd0 v' e_x) = -grad p' + div tau',   div u' = 0,
    tau'_xx = -tau'_yy = 2 eta0 d'_xx,
    tau'_xy = 2 eta0 nu d'_xy + m p',    eta0 = mu(I0) p0 / gd0,
    nu = I0 mu'(I0) / mu(I0),            m = mu(I0) (1 - nu/2).

(The shear component follows from d(eta)/dp = eta/p (1 - nu/2) and
d(eta)/d|gd| = -eta/|gd| (1 - nu), with d|gd|' = 2 d'_xy.)

What is frozen: the perturbations live in a doubly periodic box carried
with the flow at one height, with a fixed wave-vector lattice. The base
advection gd0 y d/dx, which would tilt every wave vector (Kelvin modes), is
dropped; the lift-up term gd0 v' is kept. This is the frozen-coefficient
(short-time) problem of Barker et al.; it is exact at times short against
1/gd0 and, since ill-posed growth rates grow like |k|^2, in the limit that
decides well-posedness.

Units: time 1/gd0, length the viscous length l = sqrt(eta0/(rho gd0)) =
d sqrt(mu(I0)/phi)/I0, stress eta0 gd0 = mu(I0) p0. The equations then hold
only two numbers, nu and m, both functions of I0 through the law.

Space: a staggered (MAC) grid of N x N cells on a box `aspect` long in the
flow direction and `height` across it (u' on x-faces, v' on y-faces, p' and
the normal stresses at centres, the shear stress at corners), second-order
differences. Pressure: the constraint d(div u')/dt = 0 gives an anisotropic
Poisson equation for p' (p' enters the shear stress, so it is more than a
Lagrange multiplier), solved by FFT with the symbol of the same
finite-difference operator, read off its response to a unit impulse; after
each step a discrete projection removes the round-off divergence. Time:
classical RK4 with dt = cfl / (spectral radius), the norm renormalised every
step (the problem is linear) so that growth is followed over any number of
e-folds. The growth rate is the least-squares slope of log ||u'|| over the
last half of the run.

In the continuum the frozen problem gives, for a wave vector at angle theta
to the flow (S = sin 2 theta), growth lambda = k^2 g(S) + O(1),
``g(S) = (m S - nu - (1 - nu) S^2) / (1 - m S)``; max_S g > 0 exactly when
the criterion Q = 4 nu^2 - 4 nu + m^2 > 0 of Barker et al. holds, and then
the growth on a grid of spacing h scales like 1/h^2, i.e. N^2.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from granular.rheology.friction import FrictionLaw

#: Box of the runs, in viscous lengths: long in the flow direction so that
#: the lattice holds wave vectors at the shallow angles to the y axis where
#: ill-posed mu(I) is unstable (tan theta ~ 0.1-0.3) already on coarse grids.
ASPECT, HEIGHT = 4.0, 1.0
#: Default run length in shear times; RK4 step dt = CFL / (spectral radius):
#: the spectrum is real and RK4 is stable on [-2.78, 0].
DURATION, CFL = 0.25, 2.0
#: A refinement raises the growth rate by more than this (in units of gd0):
#: the map's mark of ill-posedness. Well-posed rates converge as N grows.
REFINEMENT_TOL = 0.5
#: Size of the fixed table of random mode amplitudes: every grid up to this
#: size draws the same amplitude for the same wave vector.
NOISE_MODES = 512


# ------------------------------------------------------------ base state
def base_coefficients(law: FrictionLaw, I: Union[float, Sequence[float], np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """nu = I mu'/mu and m = mu (1 - nu/2) at the base inertial numbers I.

    Raises ValueError where m >= 1: the pressure equation is then not
    elliptic (1 - m S vanishes for some direction) and no projection exists.
    """
    I = np.atleast_1d(np.asarray(I, dtype=float))
    if np.any(~(I > 0)):
        raise ValueError(f"base inertial numbers must be > 0, got {I[~(I > 0)]}")
    mu = np.asarray(law.mu(I), dtype=float)
    nu = I * np.asarray(law.dmu_dI(I), dtype=float) / mu
    m = mu * (1.0 - nu / 2.0)
    if np.any(m >= 1.0):
        raise ValueError(
            f"m = mu (1 - nu/2) = {m.max():.4g} >= 1 at I = {I[np.argmax(m)]:.4g}: "
            "the pressure equation of the linearised problem is not elliptic"
        )
    return nu, m


def principal_growth(nu, m, S):
    """g(S): the k^2 coefficient of the continuum growth rate for a wave
    vector with sin(2 theta) = S (theta its angle to the flow)."""
    return (m * S - nu - (1.0 - nu) * S**2) / (1.0 - m * S)


def max_principal_growth(law: FrictionLaw, I) -> np.ndarray:
    """max over directions of g(S); positive exactly where the law is ill
    posed (Q > 0). The maximiser of the numerator is S* = m / (2 (1 - nu))."""
    nu, m = base_coefficients(law, I)
    S = np.linspace(-1.0, 1.0, 4001)[:, None]
    return principal_growth(nu, m, S).max(axis=0)


# ------------------------------------------------------------ grid and symbols
@dataclass(frozen=True)
class Box:
    """The periodic box: N x N cells, `aspect` x `height` viscous lengths."""

    N: int
    aspect: float = ASPECT
    height: float = HEIGHT

    def __post_init__(self):
        if self.N < 4 or self.N % 2:
            raise ValueError(f"N = {self.N} must be even and >= 4")

    @property
    def spacing(self) -> Tuple[float, float]:
        return self.aspect / self.N, self.height / self.N

    def wavenumbers(self) -> Tuple[np.ndarray, np.ndarray]:
        """kx, ky of the lattice, (N, N) arrays in FFT order."""
        hx, hy = self.spacing
        return np.meshgrid(
            2 * np.pi * np.fft.fftfreq(self.N, d=hx), 2 * np.pi * np.fft.fftfreq(self.N, d=hy), indexing="ij"
        )


def _growth_symbol(nu, m, Kx, Ky, c, shear: float = 1.0) -> np.ndarray:
    """Growth rate of each mode of the linear system with the difference
    symbols Kx, Ky (d/dx -> i Kx) and the centre-to-corner averaging factor c
    (the continuum: Kx = kx, Ky = ky, c = 1); nu and m broadcast against
    them (a leading axis over base states).

    The momentum right-hand side is linear in (u, v, p); the pressure is
    eliminated with d(div u)/dt = 0, leaving a 2x2 matrix whose range is the
    divergence-free direction: its one non-zero eigenvalue is its trace.
    """
    iX, iY = 1j * Kx, 1j * Ky
    one = np.ones_like(iX)
    # Stresses as coefficients of (u, v, p).
    s11 = (iX, -iY, -one)
    s22 = (-iX, iY, -one)
    s12 = (nu * iY, nu * iX, m * c * one)
    fu = [iX * a + iY * b for a, b in zip(s11, s12)]
    fu[1] = fu[1] - shear * c
    fv = [iX * a + iY * b for a, b in zip(s12, s22)]
    div = [iX * a + iY * b for a, b in zip(fu, fv)]
    with np.errstate(divide="ignore", invalid="ignore"):
        pu, pv = -div[0] / div[2], -div[1] / div[2]
        lam = fu[0] + fu[2] * pu + fv[1] + fv[2] * pv
    return np.where((Kx == 0) & (Ky == 0), np.nan, lam)


def grid_growth(law: FrictionLaw, I, box: Box, shear: float = 1.0) -> np.ndarray:
    """Dispersion relation of the discretised problem: growth rate of every
    lattice mode, shape (len(I), N, N) (NaN for the mean mode). Real up to
    round-off; the real part is returned."""
    nu, m = base_coefficients(law, I)
    kx, ky = box.wavenumbers()
    hx, hy = box.spacing
    Kx, Ky = 2 / hx * np.sin(kx * hx / 2), 2 / hy * np.sin(ky * hy / 2)
    c = np.cos(kx * hx / 2) * np.cos(ky * hy / 2)
    return _growth_symbol(nu[:, None, None], m[:, None, None], Kx, Ky, c, shear).real


def continuum_growth(law: FrictionLaw, I, kx, ky) -> np.ndarray:
    """Dispersion relation of the continuum frozen problem at wave vectors
    (kx, ky) (arrays of one shape), shape (len(I),) + that shape."""
    nu, m = base_coefficients(law, I)
    kx, ky = np.broadcast_arrays(np.asarray(kx, float), np.asarray(ky, float))
    shape = (-1,) + (1,) * kx.ndim
    return _growth_symbol(nu.reshape(shape), m.reshape(shape), kx, ky, np.ones_like(kx)).real


# ------------------------------------------------------------ the transient solver
def _dp(a, axis, h):
    """Forward difference (a[i+1] - a[i]) / h."""
    return (np.roll(a, -1, axis) - a) / h


def _dm(a, axis, h):
    """Backward difference (a[i] - a[i-1]) / h."""
    return (a - np.roll(a, 1, axis)) / h


def _am(a, axis):
    """Average (a[i] + a[i-1]) / 2."""
    return 0.5 * (a + np.roll(a, 1, axis))


def _ap(a, axis):
    """Average (a[i] + a[i+1]) / 2."""
    return 0.5 * (a + np.roll(a, -1, axis))


X, Y = -2, -1  # array axes of x (flow) and y (gradient); a leading axis runs over base states


class LinearisedShear:
    """The discretised frozen problem for a batch of base states on one box.

    Parameters
    ----------
    law: friction law mu(I).
    I: base inertial numbers (the batch; one run advances all of them).
    box: the grid.
    shear: the lift-up coefficient (1 in these units; 0 drops it).
    """

    def __init__(self, law: FrictionLaw, I, box: Box, shear: float = 1.0):
        self.law, self.box, self.shear = law, box, float(shear)
        self.I = np.atleast_1d(np.asarray(I, dtype=float))
        nu, m = base_coefficients(law, self.I)
        self.nu, self.m = nu[:, None, None], m[:, None, None]
        self.hx, self.hy = box.spacing
        # Symbols of p -> div(momentum from p) (linear in m) and of div grad,
        # read off the responses to a unit impulse: exactly the operators the
        # time stepping applies.
        import scipy.fft as _fft  # here, not at module level: scipy is slow to import

        delta = np.zeros((1, box.N, box.N))
        delta[0, 0, 0] = 1.0
        a0 = _fft.rfft2(self.divergence(*self._pressure_terms(delta, 0.0)))
        a1 = _fft.rfft2(self.divergence(*self._pressure_terms(delta, 1.0))) - a0
        self._pressure_symbol = a0 + self.m * a1
        self._laplace_symbol = -a0  # with m = 0 the pressure terms are -grad p
        for sym in (self._pressure_symbol, self._laplace_symbol):
            sym[..., 0, 0] = 1.0  # mean modes: the mean pressure is arbitrary, set to 0

    # -- pieces of the right-hand side
    def _velocity_terms(self, u, v):
        """Momentum right-hand sides (on the x- and y-faces) of the stresses
        of the velocity and the lift-up term."""
        t11 = _dp(u, X, self.hx) - _dp(v, Y, self.hy)  # tau'_xx = -tau'_yy at centres (eta0 = 1)
        s12 = self.nu * (_dm(u, Y, self.hy) + _dm(v, X, self.hx))  # 2 eta0 nu d'_xy at corners
        fu = _dm(t11, X, self.hx) + _dp(s12, Y, self.hy) - self.shear * _am(_ap(v, Y), X)
        fv = _dp(s12, X, self.hx) - _dm(t11, Y, self.hy)
        return fu, fv

    def _pressure_terms(self, p, m):
        """Momentum right-hand sides of -grad p' and of the shear stress m p'
        (p' averaged from the centres to the corners)."""
        s12 = m * _am(_am(p, X), Y)
        return -_dm(p, X, self.hx) + _dp(s12, Y, self.hy), _dp(s12, X, self.hx) - _dm(p, Y, self.hy)

    def divergence(self, u, v):
        """Discrete divergence at the cell centres."""
        return _dp(u, X, self.hx) + _dp(v, Y, self.hy)

    def _solve(self, f, symbol):
        """The periodic field q with (operator of `symbol`) q = f, mean 0."""
        import scipy.fft as _fft  # here, not at module level: scipy is slow to import

        fh = _fft.rfft2(f)
        fh[..., 0, 0] = 0.0
        return _fft.irfft2(fh / symbol, s=f.shape[-2:])

    def rhs(self, u, v) -> Tuple[np.ndarray, np.ndarray]:
        """du'/dt, dv'/dt; p' from d(div u')/dt = 0."""
        fu, fv = self._velocity_terms(u, v)
        p = self._solve(-self.divergence(fu, fv), self._pressure_symbol)
        gu, gv = self._pressure_terms(p, self.m)
        return fu + gu, fv + gv

    def project(self, u, v) -> Tuple[np.ndarray, np.ndarray]:
        """The discretely divergence-free part of (u, v). The right-hand side
        keeps div u' constant; this removes the round-off that would
        otherwise sit in that neutral mode and grow relative to a decaying
        flow once the norm is renormalised."""
        phi = self._solve(self.divergence(u, v), self._laplace_symbol)
        return u - _dm(phi, X, self.hx), v - _dm(phi, Y, self.hy)

    # -- initial data and time stepping
    def noise(self, seed: int = 0) -> Tuple[np.ndarray, np.ndarray]:
        """Divergence-free grid-scale noise, the same for every base state.

        Velocity from a streamfunction on the corners (divergence-free on the
        MAC grid exactly), its modes drawn from a fixed table indexed by the
        integer wave vector, with amplitude 1/|k| so that the velocity is
        white up to the grid scale: grids of different N share the amplitudes
        of the modes they have in common.
        """
        N = self.box.N
        if N > NOISE_MODES:
            raise ValueError(f"N = {N} exceeds the noise table ({NOISE_MODES} modes)")
        table = _noise_table(seed)
        n = np.fft.fftfreq(N, d=1.0 / N).astype(int)
        amp = table[np.ix_(n % NOISE_MODES, n % NOISE_MODES)]
        kx, ky = self.box.wavenumbers()
        k = np.hypot(kx, ky)
        k[0, 0] = np.inf
        psi = np.fft.ifft2(amp / k).real * N * N
        u, v = _dp(psi, 1, self.hy), -_dp(psi, 0, self.hx)  # u = dpsi/dy, v = -dpsi/dx
        B = self.I.size
        return np.broadcast_to(u, (B, N, N)).copy(), np.broadcast_to(v, (B, N, N)).copy()

    def spectral_radius(self) -> float:
        """max |growth| over the lattice modes and the batch (sets dt)."""
        return float(np.nanmax(np.abs(grid_growth(self.law, self.I, self.box, self.shear))))

    def run(
        self,
        duration: float = DURATION,
        cfl: float = CFL,
        seed: int = 0,
        initial: Optional[Tuple[np.ndarray, np.ndarray]] = None,
        fit_from: float = 0.5,
    ) -> "TransientRun":
        """Integrate from noise (or `initial`) over `duration` shear times."""
        if not duration > 0 or not cfl > 0 or not 0 <= fit_from < 1:
            raise ValueError(f"need duration > 0, cfl > 0, 0 <= fit_from < 1; got {duration}, {cfl}, {fit_from}")
        u, v = self.noise(seed) if initial is None else (np.array(initial[0], float), np.array(initial[1], float))
        B = self.I.size
        u, v = np.broadcast_to(u, (B,) + u.shape[-2:]).copy(), np.broadcast_to(v, (B,) + v.shape[-2:]).copy()
        steps = max(1, math.ceil(duration * self.spectral_radius() / cfl))
        dt = duration / steps
        log_norm = np.empty((steps + 1, B))
        n = _norm(u, v)
        u, v, log_norm[0] = u / n[:, None, None], v / n[:, None, None], np.log(n)
        for s in range(1, steps + 1):
            k1 = self.rhs(u, v)
            k2 = self.rhs(u + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1])
            k3 = self.rhs(u + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1])
            k4 = self.rhs(u + dt * k3[0], v + dt * k3[1])
            u = u + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            u, v = self.project(u, v)
            n = _norm(u, v)  # renormalise: the problem is linear
            u, v = u / n[:, None, None], v / n[:, None, None]
            log_norm[s] = log_norm[s - 1] + np.log(n)
        div_end = float(np.abs(self.divergence(u, v)).max() * min(self.hx, self.hy))
        t = np.linspace(0.0, duration, steps + 1)
        window = t >= fit_from * duration
        slope = np.polyfit(t[window], log_norm[window], 1)[0]
        return TransientRun(
            law=self.law,
            I=self.I,
            box=self.box,
            t=t,
            log_norm=log_norm,
            growth=np.atleast_1d(slope),
            dt=dt,
            steps=steps,
            divergence=div_end,
            final=(u, v),
        )


def _norm(u, v) -> np.ndarray:
    """RMS velocity of each base state's perturbation."""
    return np.sqrt(np.mean(u * u + v * v, axis=(X, Y)))


_NOISE: Dict[int, np.ndarray] = {}


def _noise_table(seed: int) -> np.ndarray:
    """Complex Gaussian amplitudes for the integer wave vectors, by seed."""
    if seed not in _NOISE:
        rng = np.random.default_rng(seed)
        _NOISE[seed] = rng.standard_normal((NOISE_MODES, NOISE_MODES)) + 1j * rng.standard_normal(
            (NOISE_MODES, NOISE_MODES)
        )
    return _NOISE[seed]


@dataclass
class TransientRun:
    """One transient run: log of the perturbation norm against time for
    each base state, and the fitted growth rates (units of gd0)."""

    law: FrictionLaw
    I: np.ndarray
    box: Box
    t: np.ndarray
    log_norm: np.ndarray  # (steps + 1, len(I))
    growth: np.ndarray  # (len(I),)
    dt: float
    steps: int
    divergence: float  # max |div u'| h at the end, for unit RMS velocity (round-off)
    final: Tuple[np.ndarray, np.ndarray] = field(repr=False, default=None)


def transient_run(
    law: FrictionLaw,
    I,
    N: int,
    *,
    aspect: float = ASPECT,
    height: float = HEIGHT,
    duration: float = DURATION,
    cfl: float = CFL,
    seed: int = 0,
    shear: float = 1.0,
) -> TransientRun:
    """Run the linearised problem at base inertial number(s) I on an N x N
    grid from grid-scale noise; see the module docstring."""
    return LinearisedShear(law, I, Box(N, aspect, height), shear=shear).run(duration, cfl, seed)


# ------------------------------------------------------------ stability maps
@dataclass
class StabilityMap:
    """Growth rates of transient runs over base inertial numbers and grids,
    the boundary where refinement raises them, and the theory's boundary.

    ``growth[i, j]``: fitted growth rate at I[i] on the N[j] grid (units of
    gd0); ``dispersion[i, j]``: the largest growth rate of the same
    discretisation's lattice modes; ``Q[i]``: the package's indicator.
    ``ill_posed[i]``: refinement from the second-finest to the finest grid
    raised the growth rate by more than ``tol``.
    """

    law: FrictionLaw
    I: np.ndarray
    N: Tuple[int, ...]
    growth: np.ndarray
    dispersion: np.ndarray
    Q: np.ndarray
    tol: float
    settings: dict
    steps: Tuple[int, ...]

    @property
    def refinement(self) -> np.ndarray:
        """Rise of the growth rate from the second-finest to the finest grid."""
        return self.growth[:, -1] - self.growth[:, -2]

    @property
    def ill_posed(self) -> np.ndarray:
        return self.refinement > self.tol

    def theory_edges(self) -> List[float]:
        """Edges of the law's well-posed window (roots of Q) inside the I range."""
        edges = [e for w in self.law.well_posed_window() for e in w]
        return [float(e) for e in edges if self.I[0] < e < self.I[-1]]

    def numeric_edges(self) -> List[Tuple[float, float]]:
        """Brackets (I[i], I[i+1]) where the numerical mark changes."""
        flip = np.flatnonzero(self.ill_posed[1:] != self.ill_posed[:-1])
        return [(float(self.I[i]), float(self.I[i + 1])) for i in flip]

    def comparison(self) -> List[dict]:
        """For each theory edge, the nearest numerical edge (geometric mid
        of its bracket) and their distance in steps of the I grid (local
        ratio I[i+1]/I[i]); ``bracketed``: the theory edge lies in the bracket."""
        out = []
        for edge in self.theory_edges():
            best = None
            for lo, hi in self.numeric_edges():
                mid = math.sqrt(lo * hi)
                steps = abs(math.log(mid / edge)) / math.log(hi / lo)
                if best is None or steps < best["steps"]:
                    best = {
                        "theory": edge,
                        "numeric": mid,
                        "bracket": [lo, hi],
                        "steps": steps,
                        "bracketed": lo <= edge <= hi,
                    }
            out.append(
                best or {"theory": edge, "numeric": None, "bracket": None, "steps": math.inf, "bracketed": False}
            )
        return out

    def as_dict(self) -> dict:
        """All the numbers, JSON-ready."""
        return {
            "law": self.law.as_dict(),
            "I": self.I.tolist(),
            "N": list(self.N),
            "growth": self.growth.tolist(),
            "dispersion": self.dispersion.tolist(),
            "Q": self.Q.tolist(),
            "refinement": self.refinement.tolist(),
            "ill_posed_numeric": self.ill_posed.tolist(),
            "ill_posed_theory": (self.Q > 0).tolist(),
            "tol": self.tol,
            "theory_edges": self.theory_edges(),
            "numeric_edges": [list(b) for b in self.numeric_edges()],
            "comparison": self.comparison(),
            "steps": list(self.steps),
            "settings": self.settings,
        }

    @classmethod
    def from_dict(cls, data: dict, law: FrictionLaw) -> "StabilityMap":
        """The map back from :meth:`as_dict` (the law is not rebuilt from JSON)."""
        return cls(
            law=law,
            I=np.asarray(data["I"], float),
            N=tuple(data["N"]),
            growth=np.asarray(data["growth"], float),
            dispersion=np.asarray(data["dispersion"], float),
            Q=np.asarray(data["Q"], float),
            tol=float(data["tol"]),
            settings=dict(data["settings"]),
            steps=tuple(data["steps"]),
        )


def stability_map(
    law: FrictionLaw,
    I_values,
    N_values: Sequence[int] = (16, 32, 64, 128),
    *,
    aspect: float = ASPECT,
    height: float = HEIGHT,
    duration: float = DURATION,
    cfl: float = CFL,
    seed: int = 0,
    tol: float = REFINEMENT_TOL,
) -> StabilityMap:
    """Transient runs at every base I (increasing) on every grid N
    (increasing, at least two): one batched run per grid."""
    I = np.asarray(I_values, dtype=float)
    N = tuple(int(n) for n in N_values)
    if I.ndim != 1 or I.size < 2 or np.any(np.diff(I) <= 0):
        raise ValueError("I_values must be at least two increasing values")
    if len(N) < 2 or any(b <= a for a, b in zip(N, N[1:])):
        raise ValueError(f"N_values = {N} must be at least two increasing grid sizes")
    growth, dispersion, steps = np.empty((I.size, len(N))), np.empty((I.size, len(N))), []
    for j, n in enumerate(N):
        box = Box(n, aspect, height)
        run = LinearisedShear(law, I, box).run(duration, cfl, seed)
        growth[:, j] = run.growth
        dispersion[:, j] = np.nanmax(grid_growth(law, I, box), axis=(1, 2))
        steps.append(run.steps)
    settings = {
        "aspect": aspect,
        "height": height,
        "duration": duration,
        "cfl": cfl,
        "seed": seed,
        "fit": "least-squares slope of log RMS velocity over the second half of the run",
        "units": "time 1/gd0, length sqrt(eta0/(rho gd0)), eta0 = mu(I0) p0/gd0",
        "frozen": "wave vectors fixed (base advection gd0 y d/dx dropped; lift-up gd0 v' kept)",
    }
    return StabilityMap(
        law=law,
        I=I,
        N=N,
        growth=growth,
        dispersion=dispersion,
        Q=np.asarray(law.ill_posedness_indicator(I), dtype=float),
        tol=float(tol),
        settings=settings,
        steps=tuple(steps),
    )


def save_json(maps: Dict[str, StabilityMap], path: Union[str, Path]) -> Path:
    """Write the maps' numbers to one JSON file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({k: m.as_dict() for k, m in maps.items()}, indent=1) + "\n")
    return path


def _cell_edges(x: np.ndarray) -> np.ndarray:
    """Cell edges around log-spaced centres (geometric midpoints)."""
    lx = np.log(x)
    mid = 0.5 * (lx[1:] + lx[:-1])
    return np.exp(np.r_[2 * lx[0] - mid[0], mid, 2 * lx[-1] - mid[-1]])


#: Cell labels: the largest and the smallest font size [pt]; cells too
#: small for the smallest go unlabelled.
LABEL_FONT = (9.0, 5.0)


def _cell_text(g: float) -> str:
    """A growth rate in at most five characters: -0.12, 3.4, 312."""
    return f"{g:.0f}" if abs(g) >= 10 else f"{g:.1f}" if abs(g) >= 1 else f"{g:.2f}"


def _label_cells(ax, smap: StabilityMap, norm, cmap) -> Optional[float]:
    """The growth rate written in each cell, in a font sized to the cells
    (from the axes' size in the laid-out figure, the cell count and the
    longest label) and in black or white, whichever contrasts with the
    cell's colour, with a thin outline of the other over the hatching; no
    labels where the cells are too small for LABEL_FONT[1]. Returns the
    font size used (None: no labels)."""
    import matplotlib.patheffects as pe
    from matplotlib import colormaps

    width, height = ax.get_position().size * ax.figure.get_size_inches() * 72.0  # points
    texts = [[_cell_text(g) for g in row] for row in smap.growth]
    longest = max(len(t) for row in texts for t in row)
    # Digits are about 0.62 em wide; a line is about 1.2 em high.
    size = min(LABEL_FONT[0], 0.85 * width / smap.I.size / (0.62 * longest), 0.5 * height / len(smap.N))
    if size < LABEL_FONT[1]:
        return None
    colours = colormaps[cmap](norm(smap.growth))
    for i, I in enumerate(smap.I):
        for j, n in enumerate(smap.N):
            r, g, b = colours[i, j, :3]
            dark = 0.2126 * r + 0.7152 * g + 0.0722 * b < 0.5  # relative luminance
            ink, halo = ("white", "black") if dark else ("black", "white")
            ax.text(
                I,
                n,
                texts[i][j],
                ha="center",
                va="center",
                fontsize=size,
                color=ink,
                path_effects=[pe.withStroke(linewidth=1.2, foreground=halo, alpha=0.6)],
            )
    return size


def _plot_map(ax, smap: StabilityMap, title: str, norm, cmap):
    """One map: growth rate over (I, N), theory and numerical boundaries."""
    N = np.asarray(smap.N, float)
    mesh = ax.pcolormesh(_cell_edges(smap.I), _cell_edges(N), smap.growth.T, norm=norm, cmap=cmap)
    lo, hi = _cell_edges(smap.I)[[0, -1]]
    # Theory: hatch where Q > 0 (outside the well-posed window), dashed at Q = 0.
    inside = [(max(a, lo), min(b, hi)) for a, b in smap.law.well_posed_window() if b > lo and a < hi]
    cuts = [lo] + [e for w in inside for e in w] + [hi]
    for a, b in zip(cuts[::2], cuts[1::2]):
        if b > a:
            ax.axvspan(a, b, facecolor="none", edgecolor="0.35", hatch="//", lw=0, label="theory: ill posed (Q > 0)")
    for e in smap.theory_edges():
        ax.axvline(e, color="k", ls="--", lw=1.2, label="theory: Q = 0")
    for a, b in smap.numeric_edges():
        ax.axvline(math.sqrt(a * b), color="tab:green", lw=2.5, alpha=0.8, label="runs: growth rises with N")
    ax.set(xscale="log", yscale="log", xlabel="base inertial number I0", ylabel="grid N (N x N cells)", title=title)
    ax.set_yticks(N)
    ax.set_yticklabels([str(int(n)) for n in N])
    ax.minorticks_off()
    ax.set_xticks([10.0**e for e in range(int(math.floor(math.log10(lo))), int(math.ceil(math.log10(hi))) + 1)])
    ax.set_xlim(lo, hi)
    return mesh


def plot_maps(
    maps: Dict[str, StabilityMap],
    path: Union[str, Path],
    representative: Sequence[Tuple[str, float]] = (),
    titles: Optional[Dict[str, str]] = None,
) -> Path:
    """Figure: one panel per map (growth rate over I and N; hatched where
    the theory says ill posed; dashed: Q = 0; green: where the runs'
    growth rate starts rising with N), and a last panel of growth rate
    against N at the `representative` (map name, I) pairs (nearest I on the
    map), transient runs (solid) and dispersion relation (dotted), with an
    N^2 reference. `titles` maps map names to panel titles."""
    # pyplot's own backend choice (Agg without a display): setting one here
    # would switch a notebook's.
    import matplotlib.pyplot as plt
    from matplotlib.colors import SymLogNorm

    from granular.io.plot import save_figure

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    top = max(float(np.abs(m.growth).max()) for m in maps.values())
    norm, cmap = SymLogNorm(linthresh=1.0, vmin=-top, vmax=top, base=10), "RdBu_r"
    fig, axes = plt.subplots(
        1,
        len(maps) + 1,
        figsize=(5.4 * (len(maps) + 1), 4.8),
        layout="constrained",
        gridspec_kw={"width_ratios": [1.2] * len(maps) + [1.0]},
    )
    handles = {}
    for ax, (name, smap) in zip(axes, maps.items()):
        mesh = _plot_map(ax, smap, (titles or {}).get(name, name), norm, cmap)
        handles.update({lab: h for h, lab in zip(*ax.get_legend_handles_labels())})
    fig.colorbar(mesh, ax=axes[len(maps) - 1], label="growth rate of ||u'|| / gd0")
    fig.legend(handles.values(), handles.keys(), loc="outside lower left", ncol=3, fontsize=8, frameon=False)
    ax = axes[-1]
    for k, (name, I) in enumerate(representative):
        smap = maps[name]
        i = int(np.argmin(np.abs(np.log(smap.I / I))))
        color = f"C{k}"
        label = f"{(titles or {}).get(name, name)}, I0 = {smap.I[i]:.3g}"
        ax.plot(smap.N, smap.growth[i], "o-", color=color, label=label)
        ax.plot(smap.N, smap.dispersion[i], ":", color=color)
    if representative:
        smap = maps[representative[0][0]]
        i = int(np.argmin(np.abs(np.log(smap.I / representative[0][1]))))
        N = np.asarray(smap.N, float)
        ax.plot(N, smap.dispersion[i, -1] * (N / N[-1]) ** 2, "k--", lw=0.8, label="~ N^2")
    ax.set(
        xscale="log",
        yscale="symlog",
        xlabel="grid N",
        ylabel="growth rate / gd0",
        title="growth against refinement (dotted: dispersion)",
    )
    ax.set_xticks(list(next(iter(maps.values())).N))
    ax.set_xticklabels([str(n) for n in next(iter(maps.values())).N])
    ax.minorticks_off()
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.legend(fontsize=7)
    # The cells' values last, sized to the cells of the laid-out figure.
    fig.draw_without_rendering()
    for ax, smap in zip(axes, maps.values()):
        _label_cells(ax, smap, norm, cmap)
    try:  # all at once (granular.io.plot.save_figure): never a half-written PNG
        save_figure(fig, path, dpi=130, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path
