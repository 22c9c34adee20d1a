"""Gas residence-time distributions of a moving bed (MODELS 5; thesis
T5.25-5.27): local axial dispersion with the fixed-bed correlation of Wen &
Fan, combined across the section weighted by the local gas flux.

Each streamtube (a point of the section) carries gas at the interstitial
velocity w_g up a bed of length L with axial dispersion D = w_g d / Pe_p,
``1/Pe_p = 0.3/(Sc Re_p) + 0.5/(1 + 3.8/(Sc Re_p))``. Its RTD is the
first-passage time of that drift and diffusion over L (the open-open
vessel measured by flux),
``E(t) = L / sqrt(4 pi D t^3) exp(-(L - w_g t)^2 / (4 D t))``,
which integrates to 1 with mean L/w_g exactly. The section's RTD is the
flux-weighted mixture; its mean is the void volume over the gas flow.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from granular import _validate as _v
from granular.result import Result
from granular.rheology import wen_fan_peclet


def _weights(y: np.ndarray, geometry: str) -> np.ndarray:
    """Trapezoid weights of the section's area integral on the faces y."""
    a = 2.0 * np.ones_like(y) if geometry == "slot" else 2.0 * math.pi * y
    w = np.zeros_like(y)
    dy = np.diff(y)
    w[:-1] += 0.5 * dy * a[:-1]
    w[1:] += 0.5 * dy * a[1:]
    return w


def local_rtd(t: np.ndarray, length: float, velocity: float, dispersion: float) -> np.ndarray:
    """First-passage RTD of drift `velocity` and dispersion over `length`."""
    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    pos = t > 0
    tp = t[pos]
    out[pos] = (
        length
        / np.sqrt(4 * math.pi * dispersion * tp**3)
        * np.exp(-((length - velocity * tp) ** 2) / (4 * dispersion * tp))
    )
    return out


def residence_time_distribution(
    result: Result, length: float, t: Optional[np.ndarray] = None, schmidt: float = 0.7, points: int = 800
) -> dict:
    """The gas RTD of a MovingBed result over a bed of `length` [m].

    Returns t [s], E [1/s] (the flux-weighted mixture), mean (its first
    moment by quadrature), void_time (void volume over gas flow: the exact
    mean), and the local interstitial velocity, dispersion and weight of
    each point. Raises ValueError where the gas does not rise everywhere
    (no residence time down there)."""
    length = _v.Real(0.0, 1e6, hi_open=False, unit="m").check("length", length)
    schmidt = _v.LAWS["wen_fan_peclet"]["schmidt"].check("schmidt", schmidt)
    points = _v.Integer(2, 10_000_000).check("points", points)
    scene = result.meta["scene"]
    y = result["x"]
    w_g = result["gas_interstitial_velocity"]
    eps = result["porosity"]
    if np.any(w_g <= 0):
        raise ValueError(
            "the gas does not rise everywhere in this section (it is dragged down near the "
            "centre): no residence-time distribution"
        )
    gas = scene["gas"]
    U = result["gas_relative_superficial_velocity"]
    Re = gas["rho_g"] * np.abs(U) * gas["d"] / gas["eta_g"]
    pe = np.array([wen_fan_peclet(max(r, 1e-300), schmidt) for r in Re])
    D = w_g * gas["d"] / pe
    q = eps * w_g  # lab-frame superficial gas flux of each streamtube
    A = _weights(y, scene["geometry"])
    flux = q * A
    weight = flux / flux.sum()
    void_time = length * float(np.sum(eps * A)) / float(flux.sum())
    if t is None:
        t_mean = length / w_g
        t = np.linspace(0.0, 4.0 * float(t_mean.max()), points)
    E = np.zeros_like(np.asarray(t, dtype=float))
    for wi, vi, Di in zip(weight, w_g, D):
        E += wi * local_rtd(t, length, vi, Di)
    mean = float(np.trapz(t * E, t) if not hasattr(np, "trapezoid") else np.trapezoid(t * E, t))
    return {
        "t": np.asarray(t, dtype=float),
        "E": E,
        "mean": mean,
        "void_time": void_time,
        "velocity": w_g,
        "dispersion": D,
        "weight": weight,
        "peclet_particle": pe,
    }


def fixed_bed_rtd(bed, gas_flow_rate: float, length: float, t: np.ndarray, schmidt: float = 0.7) -> dict:
    """RTD of the same section as a fixed bed (solids at rest, uniform
    porosity 1 - phi_max) carrying the same gas flow rate."""
    m, gas = bed.material, bed.gas
    eps = 1.0 - m.phi_max
    area = 2 * bed.half_width if bed.geometry == "slot" else math.pi * bed.half_width**2
    U = gas_flow_rate / area
    if not U > 0:
        raise ValueError(f"gas_flow_rate = {gas_flow_rate!r} must be > 0 (upward)")
    w = U / eps
    pe = wen_fan_peclet(float(gas.reynolds(U)), schmidt)
    D = w * gas.d / pe
    E = local_rtd(t, length, w, D)
    return {
        "t": np.asarray(t, dtype=float),
        "E": E,
        "mean": length / w,
        "velocity": w,
        "dispersion": D,
        "pressure_gradient": float(gas.pressure_gradient(U, eps)),
    }


__all__ = ["residence_time_distribution", "fixed_bed_rtd", "local_rtd"]
