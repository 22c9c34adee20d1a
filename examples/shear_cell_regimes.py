"""The three localisation regimes of the confined shear cell (MODELS 7, J-A3):
depth profiles of incompressible mu(I) between a bottom wall moving at V and
a rough top wall at rest that carries the pressure P, with flat sidewalls a
gap W apart.

    python examples/shear_cell_regimes.py [--out results/shear_cell] [--quick]

Scene: the glass beads of the shear cell (d = 4 mm), W = 10 d, H = 45 d,
V = 0.1 m/s, lateral stress ratio K = 1. The sources give no mu(I) constants
for these beads: mu_s = 0.38, mu_2 = 0.64, I_0 = 0.279 are assumed here.
The balances d sigma_zx/dz = -(2/W) mu_w(v) K sigma_zz and
d sigma_zz/dz = -rho g decide where the layer shears:
  A  strong sidewall friction (saturating law mu_w = 0.5 v/(0.01 + v)),
     moderate load, 500 Pa: sigma_zx/sigma_zz falls with height and the
     shear stays at the moving bottom, decaying over half a grain; the law
     has no friction at rest, so the layer above creeps rigidly at about
     1 % of V and the ratio, rising again under the light top, shears a
     thin layer under the top wall;
  B  frictionless sidewalls, light load, 50 Pa: sigma_zx is uniform, the
     ratio rises towards the lightly loaded top and the shear goes there;
  C  frictionless sidewalls, a very heavy load and fast shear, 1e6 Pa and
     V = 10 m/s: the ratio is nearly uniform and so is the shear (each
     third of the depth carries a third of it). At 1e5 Pa and 0.1 m/s the
     same walls still shear only the top quarter (labelled B).
The regimes are told apart by where the shear is (the scene's
``regime``: the shares of the velocity difference in the thirds of the
depth, diagnostics shear_fraction_*).
The decay length (of the shear rate, fitted over its decaying part only) is swept
against the top pressure, 20 Pa to 1e5 Pa, with and without sidewall
friction; the regime diagnosed at each point is marked. The thin top layer
of regime B needs a fine grid: 12800 cells (the length within a few %;
1600 with --quick, which keeps the regimes, not that length).

The granular-temperature model (MODELS 2.5; Eyring constants assumed here:
eta_0 = k_0 = 1 1/s, theta* = 10 m^2/s^2, mu = 0.4, theta = 1 m^2/s^2 at the
moving wall, insulated top) replaces the rigid zones by creep: with the
sidewall friction of A the velocity falls over about a grain from the
moving wall and the layer above creeps; its decay length is swept against
the load too.

Writes to --out: regime_A.h5, regime_B.h5, regime_C.h5, temperature_A.h5
(granular.load reads them) and shear_cell_regimes.png (profiles, stress ratios, decay length
against pressure); prints a summary table. Under mpirun the pressure sweep
is shared among the ranks; rank 0 writes the figure and reports.
"""

import argparse
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular
from granular import rheology

BEADS = granular.materials.get("glass_beads_shear_cell").replace(mu_s=0.38, mu_2=0.64, I_0=0.279)
D = BEADS.d
W, H, V = 10 * D, 45 * D, 0.1
SIDEWALL = rheology.SaturatingWallFriction(0.5, 0.01, 1.0)
TEMPERATURE = {"rho": BEADS.rho_p * 0.6, "eta_0": 1.0, "k_0": 1.0, "theta_star": 10.0, "mu": 0.4}  # assumed
REGIMES = {
    "A": ("sidewall friction, 500 Pa", 500.0, SIDEWALL, V),
    "B": ("frictionless sidewalls, 50 Pa", 50.0, None, V),
    "C": ("frictionless, 1e6 Pa, 10 m/s", 1e6, None, 10.0),
}


def cell(pressure, sidewall, cells, velocity=V):
    return granular.ShearCellProfile(
        BEADS, height=H, gap=W, velocity=velocity, pressure=pressure, sidewall=sidewall, cells=cells
    ).solve()


def temperature_cell(pressure, cells):
    return granular.ShearCellProfile(
        BEADS.replace(temperature=TEMPERATURE),
        height=H,
        gap=W,
        velocity=V,
        pressure=pressure,
        sidewall=SIDEWALL,
        model="granular_temperature",
        cells=cells,
    ).solve()


def sweep(pressures, cells, comm):
    """Decay length / d at each pressure, without and with sidewall friction;
    the solves are dealt out to the ranks and gathered on all of them."""
    # wall 0: frictionless, 1: sidewall friction, 2: sidewall friction with
    # the granular-temperature model (on its own, coarser grid).
    tasks = [(k, wall) for wall in (0, 1, 2) for k in range(len(pressures))]
    mine = {
        (k, wall): (
            temperature_cell(pressures[k], cells // 8)
            if wall == 2
            else cell(pressures[k], SIDEWALL if wall else None, cells)
        ).diagnostics
        for k, wall in tasks[comm.Get_rank() :: comm.Get_size()]
    }
    found = {key: g for part in comm.allgather(mine) for key, g in part.items()}
    return {
        wall: (
            np.array([found[k, wall]["decay_length"] / D for k in range(len(pressures))]),
            [found[k, wall]["regime"] for k in range(len(pressures))],
        )
        for wall in (0, 1, 2)
    }


def plot(runs, warm, pressures, lengths, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ((a, b), (c, e)) = plt.subplots(2, 2, figsize=(11, 8.5))
    for (key, r), color in zip(runs.items(), ("C0", "C1", "C2")):
        label = f"{key}: {REGIMES[key][0]}"
        z, u = r["z"] / D, r["u"] / REGIMES[key][3]
        a.plot(z, u, color=color, label=label)
        b.semilogy(z[u > 0], u[u > 0], color=color, label=label)
        c.plot(z, r["mu_star"], color=color, label=label)
    zt, ut = warm["z"] / D, warm["u"] / V
    a.plot(zt, ut, "k--", label="A, granular temperature")
    b.semilogy(zt[ut > 0], ut[ut > 0], "k--", label="A, granular temperature (creep)")
    a.set(
        xlim=(0, H / D),
        ylim=(0, 1.02),
        xlabel="height z/d",
        ylabel="u/V",
        title="(a) velocity profiles (bottom wall moving)",
    )
    b.set(xlim=(0, H / D), ylim=(1e-6, 1.5), xlabel="height z/d", ylabel="u/V", title="(b) the same, logarithmic")
    for mu, text in ((BEADS.mu_s, "mu_s"), (BEADS.mu_2, "mu_2")):
        c.axhline(mu, color="grey", lw=0.8, ls=":")
        c.text(25.0, mu, f" {text}", color="grey", fontsize=8, va="bottom")
    c.set(
        xlim=(0, H / D),
        ylim=(0, 0.8),
        xlabel="height z/d",
        ylabel="sigma_zx / sigma_zz",
        title="(c) stress ratio: falls (A), rises (B), nearly uniform (C)",
    )
    for wall, label, style in (
        (0, "frictionless sidewalls", "o-"),
        (1, "sidewall friction", "s--"),
        (2, "sidewall friction, granular temperature", "k^:"),
    ):
        ell, regime = lengths[wall]
        e.loglog(pressures, np.where(np.isfinite(ell), ell, np.nan), style, ms=4, label=label)
        for P, l, g in zip(pressures, ell, regime):
            if np.isfinite(l) and wall < 2:
                e.annotate(g, (P, l), textcoords="offset points", xytext=(3, 4), fontsize=7)
    e.set(
        xlabel="top pressure P [Pa]",
        ylabel="decay length / d",
        title="(d) decay length against the load (letters: regime)",
    )
    for ax, where in ((a, "center left"), (b, "lower left"), (c, "upper left"), (e, "upper left")):
        ax.legend(fontsize=8, loc=where)
    fig.suptitle(
        f"Confined shear cell, {BEADS.name} (mu(I) constants assumed), W = {W / D:g} d, H = {H / D:g} d, V = {V:g} m/s",
        fontsize=11,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results/shear_cell")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="coarser grid, short sweep, for the tests (about 5 s; the full run about 15 s)",
    )
    args, _ = parser.parse_known_args()
    comm, out = MPI.COMM_WORLD, Path(args.out)
    cells = 1600 if args.quick else 12800
    runs = {key: cell(P, sidewall, cells, velocity) for key, (_, P, sidewall, velocity) in REGIMES.items()}
    files = [r.save(out / f"regime_{key}.h5", comm=comm) for key, r in runs.items()]
    warm = temperature_cell(REGIMES["A"][1], cells // 8)
    files.append(warm.save(out / "temperature_A.h5", comm=comm))
    pressures = np.geomspace(20.0, 1e5, 4 if args.quick else 15)
    lengths = sweep(pressures, cells, comm)
    if comm.Get_rank() != 0:
        return
    plot(runs, warm, pressures, lengths, out / "shear_cell_regimes.png")
    print(f"shear cell: {BEADS.name}, W = {W / D:g} d, H = {H / D:g} d, V = {V:g} m/s, {cells} cells")
    print(f"  {'regime':36s} {'diagnosed':>9s} {'slope [1/d]':>12s} {'shear peak [d]':>15s} {'decay length [d]':>17s}")
    for key, r in runs.items():
        g = r.diagnostics
        print(
            f"  {key + ': ' + REGIMES[key][0]:36s} {g['regime']:>9s} {g['stress_ratio_slope'] * D:+12.2e} "
            f"{g['shear_peak_height'] / D:15.3g} {g['decay_length'] / D:17.3g}"
        )
    for wall, label in ((0, "frictionless sidewalls"), (1, "sidewall friction")):
        ell = lengths[wall][0]
        print(
            f"  decay length, {label}: {ell[0]:.3g} d at {pressures[0]:g} Pa to {ell[-1]:.3g} d at {pressures[-1]:g} Pa"
        )
    ell = lengths[2][0]
    g = warm.diagnostics
    print(
        f"  granular temperature, sidewall friction, {cells // 8} cells: e-folding {g['decay_length'] / D:.3g} d "
        f"at 500 Pa, creep at mid-height {g['creep_velocity'] / V:.2e} V; from {ell[0]:.3g} d at "
        f"{pressures[0]:g} Pa to {ell[-1]:.3g} d at {pressures[-1]:g} Pa"
    )
    print(f"  -> {', '.join(f.name for f in files)}, shear_cell_regimes.png in {out}")


if __name__ == "__main__":
    main()
