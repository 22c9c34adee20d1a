"""Evaluate the constitutive laws of a named material and chart them.

Until a solver lands this is the package's main job: for a material of
:mod:`granular.materials` it evaluates every law the material's data allow,
returns a :class:`granular.Result`, and draws one figure.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from granular import materials as _materials
from granular.result import Result
from granular.rheology import Regularization


def evaluate_laws(material: str = "glass_beads", pressure: float = 1000.0, n: int = 400) -> Result:
    """Evaluate the laws of ``material`` on grids of I, phi, shear rate, theta.

    pressure: confining pressure [Pa] for the viscosity curves, > 0.
    n: points per curve, >= 10.
    """
    if not (isinstance(n, int) and n >= 10):
        raise ValueError(f"n = {n!r} is outside its valid range: an integer >= 10")
    if not (pressure > 0 and math.isfinite(pressure)):
        raise ValueError(f"pressure = {pressure!r} is outside its valid range (0, inf) Pa")
    m = _materials.get(material)
    grid, fields, diag = {}, {}, {}
    laws = {}

    if m.mu_s is not None and m.mu_2 is not None and m.I_0 is not None:
        I = np.geomspace(1e-5, 1e2, n)
        grid["I"] = I
        jop, pr = m.mu_i(), m.partially_regularized_mu_i()
        fields["mu"] = jop.mu(I)
        fields["mu_partially_regularized"] = pr.mu(I)
        fields["ill_posedness_indicator"] = jop.ill_posedness_indicator(I)
        fields["ill_posedness_indicator_partially_regularized"] = pr.ill_posedness_indicator(I)
        ((lo, hi),) = jop.well_posed_window()
        diag.update(
            well_posed_I_min=lo,
            well_posed_I_max=hi,
            partial_regularization_threshold=pr.threshold,
            partially_regularized_well_posed_I_max=pr.well_posed_window()[-1][1],
        )
        laws["mu_i"] = jop.as_dict()
        laws["partially_regularized_mu_i"] = pr.as_dict()
        if m.d is not None and m.rho_p is not None:
            gd = np.geomspace(1e-3, 1e3, n)
            grid["shear_rate"] = gd
            for label, reg in (
                ("none", None),
                ("gd_min", Regularization(gd_min=1e-1)),
                ("cap", Regularization(eta_max=1e3, cap_form="smooth")),
            ):
                rheo = m.inertial_rheology(reg)
                fields[f"viscosity_{label}"] = rheo.viscosity(pressure, gd)
            fields["inertial_number_of_shear_rate"] = m.inertial_rheology().inertial_number(pressure, gd)
    if m.mu_0 is not None and m.b_mu is not None:
        grid.setdefault("I", np.geomspace(1e-5, 1e2, n))
        fields["mu_linear"] = m.linear_mu_i().mu(grid["I"])
        laws["linear_mu_i"] = m.linear_mu_i().as_dict()
    if m.phi_max is not None and m.phi_min is not None:
        dil = m.dilatancy()
        I_lin = np.linspace(0.0, 1.2 * dil.I_saturation, n)
        grid["I_dilatancy"] = I_lin
        fields["phi"] = dil.solid_fraction(I_lin)
        laws["dilatancy"] = dil.as_dict()
        if m.mu_s is not None and m.mu_2 is not None and m.I_0 is not None and m.phi_min > 0:
            c = m.phi_closure()
            phi = np.linspace(m.phi_min, m.phi_max, n, endpoint=False)
            grid["phi"] = phi
            fields["closure_pressure_at_unit_shear_rate"] = c.pressure(phi, 1.0)
            fields["closure_G"] = c.G(phi)
    if m.temperature:
        ey = m.eyring()
        theta = np.geomspace(0.1, 1e3, n) * ey.theta_star / 10.0
        grid["theta"] = theta
        fields["eyring_viscosity"] = ey.viscosity(theta)
        laws["eyring"] = ey.as_dict()
    if m.yield_stress:
        ys = m.yield_stress_model()
        T = np.geomspace(1e-3, 1e2, n) * 9.81 * m.d
        grid["T"] = T
        fields["yield_stress_f"] = ys.f(T)
    if not fields:
        raise ValueError(f"material {material!r} has too few values in its sources to evaluate any law")
    return Result(
        fields=fields,
        grid=grid,
        diagnostics=diag,
        meta={
            "scene": {"job": "laws", "material": m.as_dict()},
            "parameters": {"pressure": pressure, "n": n, "laws": laws},
        },
    )


def plot_laws(result: Result, path) -> Path:
    """Draw the curves of :func:`evaluate_laws` into one PNG."""
    # pyplot's own backend choice (Agg without a display): setting one here
    # would switch a notebook's.
    import matplotlib.pyplot as plt

    from granular.io.plot import save_figure

    panels = []
    f, g, d = result.fields, result.grid, result.diagnostics
    if "mu" in f:
        panels.append("mu")
        panels.append("Q")
    if "viscosity_none" in f:
        panels.append("eta")
    if "phi" in f:
        panels.append("phi")
    if "eyring_viscosity" in f:
        panels.append("eyring")
    if "yield_stress_f" in f:
        panels.append("f")
    if "mu_linear" in f and "mu" not in f:
        panels.append("mu_linear")
    cols = min(3, len(panels))
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.8 * rows), squeeze=False)
    name = result.meta["scene"]["material"]["name"]
    for ax, panel in zip(axes.flat, panels):
        if panel == "mu":
            ax.semilogx(g["I"], f["mu"], label="mu(I) (Jop)")
            ax.semilogx(g["I"], f["mu_partially_regularized"], "--", label="partially regularised")
            ax.axvspan(d["well_posed_I_min"], d["well_posed_I_max"], color="g", alpha=0.1, label="well posed (Jop)")
            ax.axvline(d["partial_regularization_threshold"], color="k", lw=0.6)
            ax.set(xlabel="I", ylabel="mu = tau/p", title="friction law")
            ax.legend(fontsize=7)
        elif panel == "Q":
            ax.semilogx(g["I"], f["ill_posedness_indicator"], label="mu(I)")
            ax.semilogx(g["I"], f["ill_posedness_indicator_partially_regularized"], "--", label="partially regularised")
            ax.axhline(0, color="k", lw=0.6)
            ax.set(
                xlabel="I",
                ylabel="Q(I) (< 0: well posed)",
                title="well-posedness (Barker et al. 2015)",
                ylim=(-0.6, 0.4),
            )
            ax.legend(fontsize=7)
        elif panel == "eta":
            for label in ("none", "gd_min", "cap"):
                ax.loglog(
                    g["shear_rate"],
                    f[f"viscosity_{label}"],
                    label={"none": "unregularised", "gd_min": "gd_min = 0.1/s", "cap": "eta_max = 1e3 Pa s (smooth)"}[
                        label
                    ],
                )
            ax.set(
                xlabel="shear rate [1/s]",
                ylabel="eta [Pa s]",
                title=f"apparent viscosity at p = {result.meta['parameters']['pressure']:g} Pa",
            )
            ax.legend(fontsize=7)
        elif panel == "phi":
            ax.plot(g["I_dilatancy"], f["phi"])
            ax.set(xlabel="I", ylabel="phi", title="linear dilatancy")
        elif panel == "eyring":
            ax.loglog(g["theta"], f["eyring_viscosity"])
            ax.set(xlabel="theta [m^2/s^2]", ylabel="eta [Pa s]", title="Eyring viscosity (capped)")
        elif panel == "f":
            ax.loglog(g["T"], f["yield_stress_f"])
            ax.set(xlabel="T [m^2/s^2]", ylabel="f(T)", title="yield-stress model f(T) (DEM fit)")
        elif panel == "mu_linear":
            ax.plot(g["I"], f["mu_linear"])
            ax.set(xlabel="I", ylabel="mu", title="linear mu(I)", xlim=(0, 1))
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.suptitle(f"granular: constitutive laws of '{name}'")
    fig.tight_layout()
    path = Path(path)
    try:
        save_figure(fig, path, dpi=120)  # all at once: never a half-written PNG
    finally:
        plt.close(fig)
    return path


def run(material: str = "glass_beads", out: str = "results", comm=None) -> Result:
    """Evaluate, save ``<out>/laws_<material>.h5`` and plot
    ``<out>/laws_<material>.png`` (plot drawn on rank 0 only)."""
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    result = evaluate_laws(material)
    out_dir = Path(out)
    h5 = result.save(out_dir / f"laws_{material}.h5", comm=comm)
    png = out_dir / f"laws_{material}.png"
    if comm.Get_rank() == 0:
        plot_laws(result, png)
        print(f"granular: laws of '{material}' -> {h5} and {png}")
        for k, v in result.diagnostics.items():
            print(f"  {k} = {v:.6g}")
    comm.Barrier()
    return result
