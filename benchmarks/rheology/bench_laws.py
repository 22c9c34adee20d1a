"""Vectorised law evaluation: granular's native loops against the same
formulas written in plain NumPy, measured in one run.

    python benchmarks/rheology/bench_laws.py [--n 1000000]

Writes benchmarks/results/rheology.json: evaluations per second for each law,
native (value and derivatives, one call) and NumPy (value only, and value
plus derivatives), and their ratios. Never pass/fail on time.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import best_time, write  # noqa: E402

from granular import rheology as rh  # noqa: E402
from granular._vectorize import evaluate  # noqa: E402

MU_S, MU_2, I_0, D, RHO = 0.3819, 0.6435, 0.279, 5e-4, 2500.0


def numpy_mu(I):
    return MU_S + (MU_2 - MU_S) * I / (I_0 + I)


def numpy_mu_and_derivative(I):
    s = I_0 + I
    return MU_S + (MU_2 - MU_S) * I / s, (MU_2 - MU_S) * I_0 / s**2


def numpy_viscosity(p, gd):
    I = gd * D * np.sqrt(RHO / p)
    return numpy_mu(I) * p / gd


def numpy_viscosity_and_derivatives(p, gd):
    I = gd * D * np.sqrt(RHO / p)
    m, dm = numpy_mu_and_derivative(I)
    nu = I * dm / m
    eta = m * p / gd
    return eta, eta / p * (1 - nu / 2), -eta / gd * (1 - nu)


def numpy_eyring(theta, hot=1000.0 * 9e-6, theta_star=10.0, cap=9e3):
    return np.minimum(hot * np.exp(theta_star / theta), cap)


def numpy_eyring_and_derivatives(theta, hot=1000.0 * 9e-6, theta_star=10.0, cap=9e3):
    raw = hot * np.exp(theta_star / theta)
    capped = raw >= cap
    eta = np.where(capped, cap, raw)
    return eta, np.where(capped, 0.0, -raw * theta_star / theta**2), np.where(capped, 0.0, raw / 1000.0)


def numpy_closure_pressure(phi, gd, phi_max=0.83, phi_min=0.75):
    F = (phi_max - phi) / (phi_max - phi_min)
    return RHO * (D * gd / F) ** 2


def numpy_closure_pressure_and_derivatives(phi, gd, phi_max=0.83, phi_min=0.75):
    w = phi_max - phi_min
    h = (w / (phi_max - phi)) ** 2
    s = RHO * D * D
    return s * h * gd**2, s * 2 * h / (phi_max - phi) * gd**2, 2 * s * h * gd


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    n, rng = args.n, np.random.default_rng(0)
    I = rng.uniform(1e-4, 2.0, n)
    p = rng.uniform(10.0, 1e5, n)
    gd = rng.uniform(1e-2, 1e2, n)
    theta = rng.uniform(0.5, 50.0, n)
    phi = rng.uniform(0.75, 0.829, n)

    law = rh.MuI(MU_S, MU_2, I_0)
    rheo = rh.InertialRheology(law, D, RHO)
    ey = rh.EyringTemperatureModel()
    cl = rh.PhiClosure(law, 0.83, 0.75, D, RHO)
    cases = {
        "mu(I)": (
            lambda: evaluate(law._cpp.mu, I),
            lambda: numpy_mu(I),
            lambda: numpy_mu_and_derivative(I),
            lambda: np.max(np.abs(law.mu(I) - numpy_mu(I)) / numpy_mu(I)),
        ),
        "viscosity(p, gd)": (
            lambda: evaluate(rheo._cpp.viscosity, p, gd),
            lambda: numpy_viscosity(p, gd),
            lambda: numpy_viscosity_and_derivatives(p, gd),
            lambda: np.max(np.abs(rheo.viscosity(p, gd) / numpy_viscosity(p, gd) - 1)),
        ),
        "eyring viscosity(theta)": (
            lambda: evaluate(ey._cpp.viscosity, theta, 1000.0),
            lambda: numpy_eyring(theta),
            lambda: numpy_eyring_and_derivatives(theta),
            lambda: np.max(np.abs(ey.viscosity(theta) / numpy_eyring(theta) - 1)),
        ),
        "closure pressure(phi, gd)": (
            lambda: evaluate(cl._cpp.pressure, phi, gd),
            lambda: numpy_closure_pressure(phi, gd),
            lambda: numpy_closure_pressure_and_derivatives(phi, gd),
            lambda: np.max(np.abs(cl.pressure(phi, gd) / numpy_closure_pressure(phi, gd) - 1)),
        ),
    }
    rows = {}
    print(
        f"{'law':28s} {'native [Meval/s]':>17s} {'numpy value':>12s} {'numpy v+d':>10s} "
        f"{'ratio (value)':>14s} {'ratio (v+d)':>12s}  max rel. diff"
    )
    for name, (native, numpy_value, numpy_full, diff) in cases.items():
        t_nat = best_time(native, args.repeat)
        t_np = best_time(numpy_value, args.repeat)
        t_full = best_time(numpy_full, args.repeat) if numpy_full else None
        row = {
            "native_evals_per_s": n / t_nat,
            "numpy_value_evals_per_s": n / t_np,
            "ratio_native_over_numpy_value": t_np / t_nat,
            "max_relative_difference": float(diff()),
        }
        if t_full:
            row["numpy_value_and_derivatives_evals_per_s"] = n / t_full
            row["ratio_native_over_numpy_value_and_derivatives"] = t_full / t_nat
        rows[name] = row
        full = f"{n / t_full / 1e6:10.1f}" if t_full else f"{'-':>10s}"
        rfull = f"{t_full / t_nat:12.2f}" if t_full else f"{'-':>12s}"
        print(
            f"{name:28s} {n / t_nat / 1e6:17.1f} {n / t_np / 1e6:12.1f} {full} {t_np / t_nat:14.2f} {rfull}"
            f"  {row['max_relative_difference']:.1e}"
        )
    path = write(
        "rheology",
        {
            "n": n,
            "repeat": args.repeat,
            "threads": 1,
            "note": "native evaluates value and derivatives in one call; ratios > 1 mean the native loop is faster",
            "cases": rows,
        },
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
