"""Fits of the wall normal stress of a silo: Janssen in the cylinder, Walker
in the converging hopper (MODELS 7, silo rows; thesis T3.36).

Both fits are least squares on the wall normal stress with the bulk weight
``rho g`` known, solved by SciPy's trust-region least squares
(:mod:`granular.analysis._lsq`);
the standard errors come from the Jacobian at the solution,
``s^2 (J^T J)^-1`` with ``s^2`` the residual variance, and those of derived
quantities (angles, asymptote) by the delta method. They assume independent
errors of equal variance; the residual of a continuum solution is model
error, not noise, so read them as a measure of how well the data pin the
parameters down rather than as confidence intervals.

The internal friction angle obtained here can be compared with the
friction coefficient ``mu`` of the fluctuating-energy model, which the
thesis finds close to tan(internal friction angle) (MODELS 2.5, T3.37).

Angles are in degrees; stresses are compressive positive, in Pa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Dict, Optional, Tuple, Union

import numpy as np

from granular.analysis._lsq import covariance, delta_stderr, least_squares

READINGS = ("active", "jaky")
GEOMETRIES = ("cylinder", "slot")


# -- input checks --------------------------------------------------------------------
def _positive(name: str, value, unit: str = "") -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number") from None
    if not (v > 0 and math.isfinite(v)):
        raise ValueError(f"{name} = {value!r} is outside its valid range (0, inf){' ' + unit if unit else ''}")
    return v


def _finite(name: str, value, unit: str = "") -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r} is outside its valid range (-inf, inf){' ' + unit if unit else ''}")
    return v


def _profile(name_pos: str, pos, stress, n_params: int) -> Tuple[np.ndarray, np.ndarray]:
    try:
        x = np.asarray(pos, dtype=float)
        s = np.asarray(stress, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name_pos} and sigma_n must be 1-D arrays of numbers") from None
    if x.ndim != 1 or s.ndim != 1 or x.shape != s.shape:
        raise ValueError(
            f"{name_pos} and sigma_n must be 1-D arrays of the same length, got shapes {x.shape} and {s.shape}"
        )
    if not np.isfinite(x).all():
        raise ValueError(f"{name_pos} contains non-finite values")
    if not np.isfinite(s).all():
        raise ValueError("sigma_n contains non-finite values")
    needed = n_params + 1  # one more than the parameters, for the standard errors
    if np.unique(x).size < needed:
        raise ValueError(
            f"{name_pos} holds {np.unique(x).size} distinct positions; this fit of {n_params} "
            f"parameters needs at least {needed}"
        )
    if not (s.max() > 0):
        raise ValueError("sigma_n has no positive (compressive) value: stresses are compressive positive")
    return x, s


def _reading(reading: str) -> str:
    if reading not in READINGS:
        raise ValueError(f"reading = {reading!r} is not one of {READINGS}")
    return reading


def _deg(rad: float) -> float:
    return math.degrees(rad)


# -- friction angles from stress ratios ---------------------------------------------------
def internal_friction_from_k(K: float, reading: str = "active") -> float:
    """Internal friction angle [deg] of a cohesionless material from
    Janssen's stress ratio K (wall normal over mean vertical stress).

    - ``"active"`` (default): the active Rankine state,
      ``K = (1 - sin phi) / (1 + sin phi)``, so
      ``sin phi = (1 - K) / (1 + K)``: the material yields with the major
      principal stress vertical, as in the cylinder of a discharging silo.
    - ``"jaky"``: Jaky's at-rest coefficient, ``K = 1 - sin phi``, so
      ``sin phi = 1 - K``: a filled silo at rest.

    NaN where the reading gives no angle (K outside (0, 1]).
    """
    _reading(reading)
    K = float(K)
    if not (0 < K <= 1):
        return float("nan")
    s = (1 - K) / (1 + K) if reading == "active" else 1 - K
    return _deg(math.asin(s))


def k_from_internal_friction(phi_deg: float, reading: str = "active") -> float:
    """Janssen's K from the internal friction angle [deg] (the inverse of
    :func:`internal_friction_from_k`)."""
    _reading(reading)
    phi = float(phi_deg)
    if not (0 <= phi < 90):
        raise ValueError(f"phi_deg = {phi_deg!r} is outside its valid range [0, 90) deg")
    s = math.sin(math.radians(phi))
    return (1 - s) / (1 + s) if reading == "active" else 1 - s


def walker_wall_ratio(phi_deg: float, half_angle_deg: float, wall_friction_angle_deg: float) -> float:
    """Ratio of the wall normal stress to the vertical stress at the wall,
    ``sigma_w / sigma_zz``, of a cohesionless material in the passive
    (converging-flow) state at a conical or wedge hopper wall of half-angle
    alpha with wall friction angle phi_w <= phi:

        sigma_w / sigma_zz = (1 + sin phi cos 2 eps) / (1 - sin phi cos(2 alpha + 2 eps)),
        2 eps = omega + phi_w,   sin omega = sin phi_w / sin phi

    (Mohr's circle of radius p sin phi about the mean stress p, cut by the
    wall yield line tau = sigma tan phi_w on its passive side; the
    horizontal plane lies 2 (90 deg - alpha) round the circle from the
    wall). At alpha = 0 and phi_w = 0 it is the passive Rankine ratio
    (1 + sin phi) / (1 - sin phi).
    """
    phi, alpha, pw = (math.radians(float(a)) for a in (phi_deg, half_angle_deg, wall_friction_angle_deg))
    s = math.sin(phi)
    if not (0 < phi < math.pi / 2) or not (0 <= pw <= phi) or not (0 < alpha < math.pi / 2):
        raise ValueError(
            "walker_wall_ratio needs 0 < phi < 90, 0 <= phi_w <= phi and 0 < alpha < 90 deg, "
            f"got phi = {phi_deg!r}, phi_w = {wall_friction_angle_deg!r}, alpha = {half_angle_deg!r}"
        )
    omega = math.asin(min(1.0, math.sin(pw) / s))
    e2 = omega + pw
    return (1 + s * math.cos(e2)) / (1 - s * math.cos(2 * alpha + e2))


def internal_friction_from_walker(ratio: float, half_angle_deg: float, wall_friction_angle_deg: float) -> float:
    """The internal friction angle [deg] whose :func:`walker_wall_ratio` is
    ``ratio`` (the ratio increases monotonically with phi on
    (phi_w, 90 deg)); NaN when no angle gives it or phi_w < 0."""
    pw = float(wall_friction_angle_deg)
    if not (math.isfinite(ratio) and math.isfinite(pw)) or pw < 0 or pw >= 90:
        return float("nan")
    lo, hi = max(pw, 1e-9), 90.0 - 1e-9

    def f(phi):
        return walker_wall_ratio(phi, half_angle_deg, pw) - ratio

    flo, fhi = f(lo), f(hi)
    if flo > 0 or fhi < 0:
        return float("nan")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-12:
            break
    return 0.5 * (lo + hi)


# -- Janssen ------------------------------------------------------------------------------
@dataclass(frozen=True)
class JanssenFit:
    """Janssen's wall stress fitted to a profile (see :func:`fit_janssen`).

    Fitted: ``wall_friction`` mu_w, ``stress_ratio`` K (unless it was given:
    ``stress_ratio_fixed``) and, if asked, the ``surcharge`` q0 (mean
    vertical stress at the free surface). ``stderr`` holds the standard error of every fitted parameter and of the
    derived ``asymptote``, ``wall_friction_angle_deg`` and
    ``internal_friction_angle_deg_<reading>`` for each reading.
    """

    geometry: str
    radius: float
    rho: float
    g: float
    z_top: float
    wall_friction: float
    stress_ratio: float
    surcharge: float
    surcharge_fitted: bool
    reading: str
    stderr: Dict[str, float]
    residual_rms: float
    n_points: int
    iterations: int
    covariance: np.ndarray = field(repr=False)
    stress_ratio_fixed: bool = False

    @property
    def hydraulic_radius(self) -> float:
        """Section area over wetted perimeter: R/2 (cylinder) or b (slot) [m]."""
        return self.radius / 2 if self.geometry == "cylinder" else self.radius

    @property
    def asymptote(self) -> float:
        """Wall normal stress deep in the silo, ``rho g A/P / mu_w`` [Pa]."""
        return self.rho * self.g * self.hydraulic_radius / self.wall_friction

    @property
    def depth_scale(self) -> float:
        """Janssen's length ``A/P / (mu_w K)`` over which the stress saturates [m]."""
        return self.hydraulic_radius / (self.wall_friction * self.stress_ratio)

    @property
    def wall_friction_angle_deg(self) -> float:
        return _deg(math.atan(self.wall_friction))

    @property
    def internal_friction_angles_deg(self) -> Dict[str, float]:
        """The internal friction angle from K under each reading."""
        return {r: internal_friction_from_k(self.stress_ratio, r) for r in READINGS}

    @property
    def internal_friction_angle_deg(self) -> float:
        """The internal friction angle from K under ``reading`` (default "active")."""
        return internal_friction_from_k(self.stress_ratio, self.reading)

    def _e(self, z) -> np.ndarray:
        h = self.z_top - np.asarray(z, dtype=float)
        return np.exp(-h / self.depth_scale)

    def wall_stress(self, z) -> np.ndarray:
        """The fitted wall normal stress at heights z [Pa]."""
        e = self._e(z)
        return self.asymptote * (1 - e) + self.stress_ratio * self.surcharge * e

    __call__ = wall_stress

    def vertical_stress(self, z) -> np.ndarray:
        """The mean vertical stress at heights z, ``sigma_w / K`` [Pa] (e.g.
        the transition stress of :func:`fit_walker`)."""
        return self.wall_stress(z) / self.stress_ratio

    def __str__(self) -> str:
        se = self.stderr
        return (
            f"Janssen fit ({self.geometry}, {self.n_points} points, residual RMS {self.residual_rms:.4g} Pa): "
            f"mu_w = {self.wall_friction:.4g} +- {se['wall_friction']:.2g} "
            f"(phi_w = {self.wall_friction_angle_deg:.3g} deg), K = {self.stress_ratio:.4g} +- "
            f"{se['stress_ratio']:.2g}, asymptote {self.asymptote:.4g} Pa, internal friction "
            f"{self.internal_friction_angle_deg:.3g} deg ({self.reading})"
        )


def _janssen_model(h: np.ndarray, rho_g: float, rh: float, mu: float, K: float, q0: float) -> np.ndarray:
    # rho g (A/P) / mu_w (1 - e) written as rho g K h (1 - e) / x with
    # x = mu_w K h / (A/P): finite as mu_w -> 0 (the hydrostatic limit
    # rho g K h), where a fit of a profile without saturation goes.
    x = h * (mu * K / rh)
    e = np.exp(-x)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(x < 1e-8, 1.0 - 0.5 * x, -np.expm1(-x) / np.where(x == 0, 1.0, x))
    return rho_g * K * h * ratio + K * q0 * e


def fit_janssen(
    z,
    sigma_n,
    radius: float,
    rho: float,
    g: float = 9.81,
    z_top: Optional[float] = None,
    geometry: str = "cylinder",
    surcharge: Union[float, str] = 0.0,
    reading: str = "active",
    stress_ratio: Optional[float] = None,
) -> JanssenFit:
    """Fit Janssen's wall normal stress to a profile sigma_n(z).

    With depth ``h = z_top - z`` below the free surface and the hydraulic
    radius ``A/P`` (R/2 in a cylinder of radius R, b in a slot of half-width
    b), the slice balance with ``sigma_w = K sigma_v`` and
    ``tau_w = mu_w sigma_w`` gives

        sigma_w(h) = (rho g A/P / mu_w) (1 - exp(-mu_w K h / (A/P)))
                     + K q0 exp(-mu_w K h / (A/P)),

    i.e. ``rho g R / (2 mu_w) (1 - exp(-2 mu_w K h / R))`` in a cylinder and
    ``rho g b / mu_w (1 - exp(-mu_w K h / b))`` in a slot, with q0 the mean
    vertical stress (surcharge) at the free surface.

    Parameters
    ----------
    z: heights of the wall points [m] (any order); sigma_n: the wall normal
        stress there [Pa], compressive positive.
    radius: R of the cylinder, or b, the half-width of the slot [m].
    rho: bulk density [kg/m^3]; g: gravity [m/s^2] (default 9.81).
    z_top: height of the free surface [m]; default the largest z.
    geometry: "cylinder" (default) or "slot".
    surcharge: the known q0 [Pa] (default 0, a free surface), or "fit" to
        fit it as a third parameter.
    reading: how ``internal_friction_angle_deg`` reads K: "active" (default:
        the active Rankine state, ``K = (1 - sin phi)/(1 + sin phi)``, the
        state of the flowing material in the cylinder of a discharging silo)
        or "jaky" (``K = 1 - sin phi``, at rest). Both readings are always in
        ``internal_friction_angles_deg``.
    stress_ratio: K held at this value instead of fitted (e.g. K = 1 for a
        continuum model without normal-stress differences, whose wall and
        vertical stresses agree): mu_w alone (and q0 if asked) is fitted,
        which keeps K and mu_w from trading off against each other.

    Returns a :class:`JanssenFit`; raises ValueError on invalid input and
    granular.SolverError if the least squares do not converge.
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry = {geometry!r} is not one of {GEOMETRIES}")
    _reading(reading)
    radius = _positive("radius", radius, "m")
    rho = _positive("rho", rho, "kg/m^3")
    g = _positive("g", g, "m/s^2")
    fit_q0 = isinstance(surcharge, str)
    if fit_q0 and surcharge != "fit":
        raise ValueError(f"surcharge = {surcharge!r} must be a stress in Pa or 'fit'")
    q0_known = 0.0 if fit_q0 else _finite("surcharge", surcharge, "Pa")
    if not fit_q0 and q0_known < 0:
        raise ValueError(f"surcharge = {surcharge!r} is outside its valid range [0, inf) Pa")
    fix_K = stress_ratio is not None
    if fix_K:
        stress_ratio = _positive("stress_ratio", stress_ratio, "")
    n_params = (3 if fit_q0 else 2) - (1 if fix_K else 0)
    z, s = _profile("z", z, sigma_n, n_params)
    if z_top is None:
        z_top = float(z.max())
    z_top = _finite("z_top", z_top, "m")
    if z.max() > z_top:
        raise ValueError(
            f"z_top = {z_top!r} is below the highest point z = {z.max()!r}: the depth z_top - z must not be negative"
        )
    h = z_top - z
    rh = radius / 2 if geometry == "cylinder" else radius
    rho_g = rho * g
    scale = float(np.max(np.abs(s)))

    # Starting point: for a fixed decay length lam = A/P / (mu_w K) the model
    # is linear in its amplitudes, so a scan over lam with linear least
    # squares finds the basin of the minimum without a guess from the user.
    h_span = max(float(h.max()), 1e-12 * max(1.0, abs(z_top)))
    best = None
    for lam in np.geomspace(h_span * 1e-3, h_span * 1e3, 121):
        e = np.exp(-h / lam)
        if fix_K:
            # For a given decay length mu_w = A/P / (lam K): the saturation
            # part is fixed; only K q0 (if fitted) is free.
            base = rho_g * lam * stress_ratio * (1 - e)
            if fit_q0:
                b = float(e @ (s - base)) / float(e @ e)
                model = base + b * e
            else:
                b, model = 0.0, base + stress_ratio * q0_known * e
            amp = rho_g * lam * stress_ratio
        elif fit_q0:
            basis = np.column_stack([1 - e, e])
            coef, *_ = np.linalg.lstsq(basis, s, rcond=None)
            amp, b = coef
            model = basis @ coef
        else:
            c = (1 - e) + q0_known / (rho_g * lam) * e
            amp = float(c @ s) / float(c @ c)
            b, model = 0.0, amp * c
        if not amp > 0:
            continue
        ssr = float(np.sum((model - s) ** 2))
        if best is None or ssr < best[0]:
            mu0 = rho_g * rh / amp
            K0 = stress_ratio if fix_K else amp / (rho_g * lam)
            q00 = b / K0 if fit_q0 else q0_known
            best = (ssr, mu0, K0, q00)
    if best is None:
        raise ValueError(
            "sigma_n does not rise with depth anywhere like a Janssen profile: no positive "
            "asymptote fits it (is z the height, increasing upwards?)"
        )
    _, mu0, K0, q00 = best

    # The solver works on log mu_w, log K (both positive; K unless fixed)
    # and q0 / scale, with the residual scaled by the largest stress, so
    # that its tolerances are relative; the covariance is computed in the
    # natural parameters. The logarithms are bounded so that exp stays a
    # positive finite double.
    def natural(u):
        mu = math.exp(min(max(u[0], -700.0), 700.0))
        K = stress_ratio if fix_K else math.exp(min(max(u[1], -700.0), 700.0))
        return mu, K, (u[-1] * scale if fit_q0 else q0_known)

    def scaled_residual(u):
        mu, K, q0 = natural(u)
        return (_janssen_model(h, rho_g, rh, mu, K, q0) - s) / scale

    u0 = [math.log(mu0)] + ([] if fix_K else [math.log(K0)]) + ([q00 / scale] if fit_q0 else [])
    u, iterations = least_squares(scaled_residual, u0)
    mu, K, q0 = natural(u)
    theta = np.array([mu] + ([] if fix_K else [K]) + ([q0] if fit_q0 else []))

    def params(t):
        """(mu_w, K, q0) from the fitted vector."""
        return t[0], (stress_ratio if fix_K else t[1]), (t[-1] if fit_q0 else q0_known)

    def residual(t):
        return _janssen_model(h, rho_g, rh, *params(t)) - s

    cov, rms = covariance(residual, theta)
    names = ["wall_friction"] + ([] if fix_K else ["stress_ratio"]) + (["surcharge"] if fit_q0 else [])
    stderr = {n: float(math.sqrt(cov[k, k])) if np.isfinite(cov[k, k]) else float("nan") for k, n in enumerate(names)}
    if fix_K:
        stderr["stress_ratio"] = 0.0
    derived: Dict[str, Callable[[np.ndarray], float]] = {
        "asymptote": lambda t: rho_g * rh / t[0],
        "wall_friction_angle_deg": lambda t: _deg(math.atan(t[0])),
    }
    for r in READINGS:
        derived[f"internal_friction_angle_deg_{r}"] = (lambda rr: lambda t: internal_friction_from_k(params(t)[1], rr))(
            r
        )
    for n, fn in derived.items():
        stderr[n] = delta_stderr(fn, theta, cov)
    return JanssenFit(
        geometry=geometry,
        radius=radius,
        rho=rho,
        g=g,
        z_top=z_top,
        wall_friction=mu,
        stress_ratio=K,
        surcharge=q0,
        surcharge_fitted=fit_q0,
        reading=reading,
        stderr=stderr,
        residual_rms=rms,
        n_points=int(z.size),
        iterations=iterations,
        covariance=cov,
        stress_ratio_fixed=fix_K,
    )


# -- Walker -------------------------------------------------------------------------------
def _one_minus_pow_over(y: np.ndarray, n: float) -> np.ndarray:
    """(1 - y^(n-1)) / (n - 1) for 0 < y <= 1, continuous through n = 1
    (where it is -ln y)."""
    ln = np.log(y)
    t = (n - 1.0) * ln
    # expm1(t)/t -> 1 as t -> 0; written so that n = 1 needs no branch.
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(np.abs(t) < 1e-8, 1.0 + 0.5 * t, np.expm1(t) / np.where(t == 0, 1.0, t))
    return -ratio * ln


def _walker_vertical(y: np.ndarray, rho_g_xt: float, n: float, sigma_t: float) -> np.ndarray:
    return rho_g_xt * y * _one_minus_pow_over(y, n) + sigma_t * y**n


#: Hopper shapes of Walker's fit: a cone, or a wedge (a planar hopper, per
#: unit depth); the number of walls a slice meets per unit of its width
#: (m = 2 for the cone, whose area grows as x^2; 1 for the wedge).
HOPPERS = {"cone": 2.0, "wedge": 1.0}


def _hopper(hopper: str) -> float:
    if hopper not in HOPPERS:
        raise ValueError(f"hopper = {hopper!r} is not one of {tuple(HOPPERS)}")
    return HOPPERS[hopper]


def walker_exponent(stress_ratio: float, wall_friction: float, half_angle_deg: float, hopper: str = "cone") -> float:
    """Walker's exponent ``n = m (D (1 + mu_w cot alpha) - 1)``, m = 2 in a
    conical hopper and 1 in a wedge (see :func:`fit_walker`)."""
    m = _hopper(hopper)
    return m * (stress_ratio * (1.0 + wall_friction / math.tan(math.radians(half_angle_deg))) - 1.0)


@dataclass(frozen=True)
class WalkerFit:
    """Walker's hopper wall stress fitted to a profile (see :func:`fit_walker`).

    Fitted: ``stress_ratio`` D = sigma_w / sigma_v (wall normal over the
    slice-mean vertical stress), ``wall_friction`` mu_w and, if asked, the
    ``transition_stress`` sigma_t (slice-mean vertical stress at the top of
    the hopper). ``stderr`` holds the standard error of each fitted
    parameter and of ``exponent``, ``wall_friction_angle_deg`` and
    ``internal_friction_angle_deg``.
    """

    half_angle_deg: float
    x_transition: float
    rho: float
    g: float
    stress_ratio: float
    wall_friction: float
    transition_stress: float
    transition_stress_fitted: bool
    wall_vertical_ratio: float
    stderr: Dict[str, float]
    residual_rms: float
    n_points: int
    iterations: int
    covariance: np.ndarray = field(repr=False)
    hopper: str = "cone"

    @property
    def exponent(self) -> float:
        """Walker's n = m (D (1 + mu_w cot alpha) - 1) (m = 2 cone, 1 wedge)."""
        return walker_exponent(self.stress_ratio, self.wall_friction, self.half_angle_deg, self.hopper)

    @property
    def wall_friction_angle_deg(self) -> float:
        return _deg(math.atan(self.wall_friction))

    @property
    def internal_friction_angle_deg(self) -> float:
        """The angle of the passive Coulomb state whose wall ratio
        sigma_w/sigma_zz (:func:`walker_wall_ratio`) equals D /
        ``wall_vertical_ratio``; NaN when none does (or mu_w < 0)."""
        return internal_friction_from_walker(
            self.stress_ratio / self.wall_vertical_ratio, self.half_angle_deg, self.wall_friction_angle_deg
        )

    def vertical_stress(self, x) -> np.ndarray:
        """The slice-mean vertical stress at distances x from the apex [Pa]."""
        y = np.asarray(x, dtype=float) / self.x_transition
        return _walker_vertical(y, self.rho * self.g * self.x_transition, self.exponent, self.transition_stress)

    def wall_stress(self, x) -> np.ndarray:
        """The fitted wall normal stress at distances x from the apex [Pa]."""
        return self.stress_ratio * self.vertical_stress(x)

    __call__ = wall_stress

    def __str__(self) -> str:
        se = self.stderr
        return (
            f"Walker fit (alpha {self.half_angle_deg:g} deg, {self.n_points} points, residual RMS "
            f"{self.residual_rms:.4g} Pa): D = {self.stress_ratio:.4g} +- {se['stress_ratio']:.2g}, "
            f"mu_w = {self.wall_friction:.4g} +- {se['wall_friction']:.2g} "
            f"(phi_w = {self.wall_friction_angle_deg:.3g} deg), n = {self.exponent:.4g}, "
            f"internal friction {self.internal_friction_angle_deg:.3g} deg"
        )


def fit_walker(
    x,
    sigma_n,
    half_angle_deg: float,
    x_transition: float,
    transition_stress: Optional[float],
    rho: float,
    g: float = 9.81,
    wall_vertical_ratio: float = 1.0,
    hopper: str = "cone",
) -> WalkerFit:
    """Fit Walker's wall normal stress in a converging conical hopper to a
    profile sigma_n(x), x the height above the (virtual) apex.

    Derivation (the differential slice of Walker 1966, Walters 1973): take a
    horizontal slice of the cone between x and x + dx, radius
    ``r = x tan(alpha)``, area ``A = pi r^2``, slice-mean vertical stress
    sigma_v. The wall band has area ``2 pi r dx / cos(alpha)``; its normal
    stress sigma_w, acting along the inward normal (-cos alpha, sin alpha),
    and its friction tau_w, acting up the wall on the material sliding down
    it, push the slice up by ``2 pi r dx (sigma_w tan(alpha) + tau_w)``.
    The vertical balance

        d(sigma_v A)/dx = -rho g A + 2 pi r (sigma_w tan(alpha) + tau_w),
        dA/dx = 2 pi r tan(alpha),

    divided by A, with ``sigma_w = D sigma_v`` and ``tau_w = mu_w sigma_w``,
    is

        d sigma_v/dx - n sigma_v / x = -rho g,
        n = 2 (D (1 + mu_w cot alpha) - 1).

    In a wedge (a planar hopper, per unit depth: ``A = 2 x tan(alpha)``, two
    wall bands of area ``dx / cos(alpha)``) the same balance gives
    ``n = D (1 + mu_w cot alpha) - 1``: in general ``n = m (D (1 + mu_w cot
    alpha) - 1)`` with m = 2 for the cone and 1 for the wedge.

    Its solution through ``sigma_v(x_t) = sigma_t`` at the transition is

        sigma_v(x) = rho g x / (n - 1) (1 - (x/x_t)^(n-1)) + sigma_t (x/x_t)^n

    (``rho g x ln(x_t/x) + sigma_t x/x_t`` at n = 1), and
    ``sigma_w = D sigma_v``. With rho g, alpha and x_t known, D sets the
    level and n the shape of the wall stress, so D and mu_w are both fitted;
    sigma_t too if it is not given (it is then the third parameter, fixed by
    the term in x^n).

    The internal friction angle follows if the material at the wall is in
    the passive Coulomb state of converging flow (Walker's assumption):
    sigma_w / sigma_zz then depends on phi, alpha and phi_w only
    (:func:`walker_wall_ratio`), and ``D = wall_vertical_ratio *
    sigma_w / sigma_zz`` with ``wall_vertical_ratio`` = vertical stress at
    the wall over its slice mean (Walker's distribution factor; default 1,
    a uniform vertical stress across the slice).

    Parameters
    ----------
    x: heights above the apex of the wall points [m], 0 < x <= x_transition;
        on a grid of granular.flow2d.grid.hopper_mapping (outlet at z = 0,
        outlet radius r_0) ``x = z + r_0 / tan(alpha)``.
    sigma_n: wall normal stress there [Pa], compressive positive.
    half_angle_deg: hopper half-angle alpha from the vertical, (0, 90) deg.
    x_transition: the top of the hopper above the apex, ``R / tan(alpha)``
        for a cylinder of radius R [m].
    transition_stress: slice-mean vertical stress at the transition [Pa]
        (e.g. ``JanssenFit.vertical_stress(z_transition)``), or None to fit it.
    rho: bulk density [kg/m^3]; g: gravity [m/s^2] (default 9.81).
    wall_vertical_ratio: see above; used for the internal friction angle only.
    hopper: "cone" (default) or "wedge".

    Returns a :class:`WalkerFit`; raises ValueError on invalid input and
    granular.SolverError if the least squares do not converge.
    """
    m = _hopper(hopper)
    alpha = _finite("half_angle_deg", half_angle_deg, "deg")
    if not (0 < alpha < 90):
        raise ValueError(f"half_angle_deg = {half_angle_deg!r} is outside its valid range (0, 90) deg")
    x_t = _positive("x_transition", x_transition, "m")
    rho = _positive("rho", rho, "kg/m^3")
    g = _positive("g", g, "m/s^2")
    wvr = _positive("wall_vertical_ratio", wall_vertical_ratio)
    fit_st = transition_stress is None
    st_known = 0.0 if fit_st else _finite("transition_stress", transition_stress, "Pa")
    if not fit_st and st_known < 0:
        raise ValueError(f"transition_stress = {transition_stress!r} is outside its valid range [0, inf) Pa")
    n_params = 3 if fit_st else 2
    x, s = _profile("x", x, sigma_n, n_params)
    if x.min() <= 0:
        raise ValueError(f"x must be positive (heights above the apex), got min(x) = {x.min()!r}")
    if x.max() > x_t * (1 + 1e-12):
        raise ValueError(
            f"x must not exceed x_transition = {x_t!r} (points above it are in the cylinder), got max(x) = {x.max()!r}"
        )
    y = np.minimum(x / x_t, 1.0)
    rgx = rho * g * x_t
    tan_a = math.tan(math.radians(alpha))
    scale = float(np.max(np.abs(s)))

    # Starting point: for a fixed exponent n the model is linear in D (and in
    # D sigma_t), so scan n, whose physical range is n > -m (D > 0, mu_w >= 0).
    best = None
    for n in np.concatenate([np.linspace(-0.975 * m, 10.0, 240), np.geomspace(10.0, 400.0, 80)[1:]]):
        with np.errstate(over="ignore", invalid="ignore"):  # y^n of a steep n: skipped below
            b1 = rgx * y * _one_minus_pow_over(y, n)
            b2 = y**n
        if not (np.isfinite(b1).all() and np.isfinite(b2).all()):
            continue
        if fit_st:
            basis = np.column_stack([b1, b2])
            coef, *_ = np.linalg.lstsq(basis, s, rcond=None)
            D = coef[0]
        else:
            c = b1 + st_known * b2
            cc = float(c @ c)
            if not cc > 0:
                continue
            D = float(c @ s) / cc
            basis, coef = c[:, None], np.array([D])
        if not (D > 0 and np.isfinite(coef).all()):
            continue
        ssr = float(np.sum((basis @ coef - s) ** 2))
        if np.isfinite(ssr) and (best is None or ssr < best[0]):
            best = (ssr, D, ((n + m) / (m * D) - 1) * tan_a, coef[1] / D if fit_st else st_known)
    if best is None:
        raise ValueError("sigma_n fits no Walker profile with a positive stress ratio D")
    _, D0, mu0, st0 = best

    def natural(u):
        return math.exp(u[0]), float(u[1]), (u[2] * scale if fit_st else st_known)

    def model(D, mu, st):
        return D * _walker_vertical(y, rgx, walker_exponent(D, mu, alpha, hopper), st)

    def scaled_residual(u):
        return (model(*natural(u)) - s) / scale

    u0 = [math.log(D0), mu0] + ([st0 / scale] if fit_st else [])
    u, iterations = least_squares(scaled_residual, u0)
    D, mu, st = natural(u)
    theta = np.array([D, mu, st] if fit_st else [D, mu])

    def residual(t):
        return model(t[0], t[1], t[2] if fit_st else st_known) - s

    cov, rms = covariance(residual, theta)
    names = ["stress_ratio", "wall_friction"] + (["transition_stress"] if fit_st else [])
    stderr = {n: float(math.sqrt(cov[k, k])) if np.isfinite(cov[k, k]) else float("nan") for k, n in enumerate(names)}
    derived: Dict[str, Callable[[np.ndarray], float]] = {
        "exponent": lambda t: walker_exponent(t[0], t[1], alpha, hopper),
        "wall_friction_angle_deg": lambda t: _deg(math.atan(t[1])),
        "internal_friction_angle_deg": lambda t: internal_friction_from_walker(
            t[0] / wvr, alpha, _deg(math.atan(t[1]))
        ),
    }
    for n, fn in derived.items():
        stderr[n] = delta_stderr(fn, theta, cov)
    return WalkerFit(
        half_angle_deg=alpha,
        x_transition=x_t,
        rho=rho,
        g=g,
        stress_ratio=D,
        wall_friction=mu,
        transition_stress=st,
        transition_stress_fitted=fit_st,
        wall_vertical_ratio=wvr,
        stderr=stderr,
        residual_rms=rms,
        n_points=int(x.size),
        iterations=iterations,
        covariance=cov,
        hopper=hopper,
    )


__all__ = [
    "fit_janssen",
    "fit_walker",
    "JanssenFit",
    "WalkerFit",
    "internal_friction_from_k",
    "k_from_internal_friction",
    "walker_wall_ratio",
    "internal_friction_from_walker",
    "walker_exponent",
]
