"""Stochastic wall-friction model (MODELS 4): one grain on a flat wall under a
constant tangential force T' and a random, piecewise-linear normal force P'(t).

    python examples/stochastic_wall.py [--out results/stochastic_wall] [--quick]

Shows, in three figures:
  wall_laws.png    time-averaged slip velocity V'_ave(T') with the fitted
                   friction law T' = (V'/(V' + c1))^gamma, and the wall
                   granular temperature theta' = var V' against V' with the
                   fitted power law theta' = c2 V'^beta_t;
  navier.png       the Navier reading for glass beads (mu(I) of Jop) with
                   mu_pw = 0.6: V' = k_lambda zeta(T') I(T' mu_pw), best-fit
                   k_lambda, against the stochastic curve;
  sensitivity.png  V'_ave(T') for other force distributions, static/dynamic
                   friction ratios and force-node spacings k.
The default run is saved to stochastic_wall.h5 (fitted constants and
k_lambda in its diagnostics). Runs the same under mpirun: every rank takes
part in the runs, rank 0 writes and reports.
"""

import argparse
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular
from granular import dem

MATERIAL, MU_PW = "glass_beads", 0.6


def sweep(quick: bool) -> np.ndarray:
    """Log spacing up to T' = 0.5, linear above (where the Navier curve lives)."""
    n_lo, n_hi = (2, 3) if quick else (6, 6)
    return np.unique(np.r_[np.geomspace(0.05, 0.5, n_lo), np.linspace(0.55, 0.95, n_hi)])


def fitted_V(T, fit):
    """V'(T') of the fitted friction law (its inverse form)."""
    x = np.asarray(T) ** (1.0 / fit["gamma"])
    return fit["c1"] * x / (1.0 - x)


def curve(ax, r, label, fmt="o-"):
    ax.errorbar(
        r.grid["T_prime"], r.fields["V_mean"], yerr=r.fields["V_mean_err"], fmt=fmt, ms=3, capsize=2, label=label
    )


def plot_laws(r, fit, path, plt):
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    T = np.linspace(0.03, 0.97, 200)
    curve(a, r, "stochastic model", fmt="o")
    a.plot(T, fitted_V(T, fit), "k-", lw=1, label=f"fit: c1 = {fit['c1']:.3g}, gamma = {fit['gamma']:.3g}")
    a.set(yscale="log", xlabel="T' = T/(mu_pw <P>)", ylabel="V'_ave", title="friction law")
    a.legend(fontsize=8)
    V, th = r.fields["V_mean"], r.fields["V_var"]
    b.errorbar(
        V,
        th,
        xerr=r.fields["V_mean_err"],
        yerr=r.fields["V_var_err"],
        fmt="o",
        ms=3,
        capsize=2,
        label="stochastic model",
    )
    v = np.geomspace(V.min(), V.max(), 100)
    b.plot(v, fit["c2"] * v ** fit["beta"], "k-", lw=1, label=f"fit: c2 = {fit['c2']:.3g}, beta_t = {fit['beta']:.3g}")
    b.set(xscale="log", yscale="log", xlabel="V'_ave", ylabel="theta' = var V'", title="wall temperature")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_navier(r, fit, k_lambda, material, path, plt):
    law = material.mu_i()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    curve(ax, r, "stochastic model", fmt="o")
    T = np.linspace(0.03, 0.97, 400)
    ax.plot(T, fitted_V(T, fit), "k-", lw=0.8, label="fitted friction law")
    N = dem.navier_curve(T, material, MU_PW, k_lambda)
    ax.plot(T[N > 0], N[N > 0], "r--", label=f"Navier, k_lambda = {k_lambda:.3g}")
    ax.axvline(law.mu_s / MU_PW, color="r", lw=0.6, ls=":", label="yield: T' mu_pw = mu_s")
    ax.set(yscale="log", xlabel="T'", ylabel="V'_ave", title=f"Navier reading: {material.name}, mu_pw = {MU_PW}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_sensitivity(base, studies, path, plt):
    titles = {
        "distribution": "force distribution",
        "friction": "mu_static/mu_dynamic",
        "spacing": "node spacing k (in tau_r)",
    }
    fig, axes = plt.subplots(1, 3, figsize=(14, 4), sharey=True)
    for ax, (key, runs) in zip(axes, studies.items()):
        for label, r in runs.items():
            curve(ax, base if r is None else r, label)
        ax.set(yscale="log", xlabel="T'", title=titles[key])
        ax.legend(fontsize=8)
    axes[0].set_ylabel("V'_ave")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results/stochastic_wall")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="small sizes, for the tests (about 5 s; the full run about 30 s on one core)",
    )
    args, _ = parser.parse_known_args()
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    T = sweep(args.quick)
    size = dict(duration=2e3, grains=16) if args.quick else dict(duration=5e4, grains=64)

    # (a) the default model: Mueth et al. forces, one Amontons coefficient, k = 1.
    base = dem.StochasticWall().run(T, comm=comm, **size)
    fit = dem.fit_wall_laws(base)
    # (b) the Navier reading for glass beads.
    material = granular.materials.get(MATERIAL)
    k_lambda = dem.navier_slip_factor(base, material, mu_pw=MU_PW)
    diag = {
        **base.diagnostics,
        "k_lambda": k_lambda,
        "mu_pw": MU_PW,
        **{k: v for k, v in fit.items() if not k.endswith("_ci95")},
    }
    result = granular.Result(**{**base.to_dict(), "diagnostics": diag})
    h5 = result.save(out / "stochastic_wall.h5", comm=comm)

    # (c) sensitivity: None stands for the default run.
    variants = {
        "distribution": {
            "Mueth (default)": None,
            "half-Gaussian": dem.StochasticWall("half_gaussian"),
            "Mueth, b = 0.15": dem.StochasticWall(dem.Mueth(b=0.15)),
            "Mueth, beta = 3": dem.StochasticWall(dem.Mueth(beta=3.0)),
            "exponential": dem.StochasticWall("exponential"),
        },
        "friction": {
            "1 (default)": None,
            "1.2": dem.StochasticWall(mu_static=1.2),
            "1.5": dem.StochasticWall(mu_static=1.5),
        },
        "spacing": {
            "k = 0.5": dem.StochasticWall(node_spacing=0.5),
            "k = 1 (default)": None,
            "k = 2": dem.StochasticWall(node_spacing=2.0),
        },
    }
    studies = {
        key: {label: None if w is None else w.run(T, comm=comm, **size) for label, w in runs.items()}
        for key, runs in variants.items()
    }

    if comm.Get_rank() == 0:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        plot_laws(base, fit, out / "wall_laws.png", plt)
        plot_navier(base, fit, k_lambda, material, out / "navier.png", plt)
        plot_sensitivity(base, studies, out / "sensitivity.png", plt)
        f = fit
        print(
            f"stochastic wall: c1 = {f['c1']:.4g} +- {f['c1_err']:.2g}, gamma = {f['gamma']:.4g} +- "
            f"{f['gamma_err']:.2g}, c2 = {f['c2']:.4g} +- {f['c2_err']:.2g}, beta_t = {f['beta']:.4g} +- "
            f"{f['beta_err']:.2g}; Navier ({MATERIAL}, mu_pw = {MU_PW}): k_lambda = {k_lambda:.4g}"
        )
        print(
            f"  {len(T)} values of T', {base.diagnostics['segments_total']} force intervals, "
            f"all converged: {base.diagnostics['all_converged']}; -> {h5} and 3 figures in {out}"
        )


if __name__ == "__main__":
    main()
