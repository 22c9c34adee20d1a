"""Scale-up of a moving bed with countercurrent gas: the worked example of
MODELS 6 (thesis 6.2, Table 6.1).

    python examples/scaleup.py [--out results/scaleup] [--quick]

Full scale (Table 6.1): a pipe of D = 2 m, grains d = 0.02 m (rho_s 1000
kg/m^3), shear band Delta_sb = 0.2 m, solids descending at v_s = 0.1 m/s,
gas rho_g 1 kg/m^3, eta_g 1.85e-5 Pa s at DP/L = 5000 Pa/m, wall friction
mu_w = 0.6, slip fraction a_s = 0.1, eps = 0.36 + a I. Model scale: d = 1 mm,
D = 0.1 m (d/D kept). granular.scaleup.model_operating_point keeps the band
inertial number (the solids velocity scales as sqrt(g' D)) and chi
(T6.14); granular.scaleup.compare evaluates both scales in closed form and
with granular.MovingBed (mu = mu_0 + b_mu I: mu_0 from the design's band
edge, b_mu from its slip fraction; see there).

Two cases: the printed dilatancy constant a = 1, and a = 5 (the moving-bed
value of thesis Table 5.1), which dilates the band five times as much and
brings its wall layer nearer to fluidisation.

DP/L = 5000 Pa/m is below fluidisation: (rho_s - rho_g)(1 - eps) g is 6272
Pa/m in the plug (eps 0.36); the dilated band is looser, and MovingBed
refuses a bed the gas fluidises anywhere, so each table's "fluidisation
margin" row gives how far its loosest point is from it.

Prints the comparison tables and writes scaleup.csv, scaleup.h5 (both
cases: granular.scaleup.read_hdf5) and scaleup.png (model/full ratios) to
--out. Under mpirun every rank computes, rank 0 prints and writes.
"""

import argparse
from pathlib import Path

from mpi4py import MPI

from granular import scaleup

D_MODEL, d_MODEL = 0.1, 1e-3
CASES = {"a1": 1.0, "a5": 5.0}  # case name: dilatancy constant a


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/scaleup")
    ap.add_argument("--quick", action="store_true", help="100 cells instead of 400 (about 3 s either way)")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    cells = 100 if args.quick else 400
    reports = {}
    for name, a in CASES.items():
        full = scaleup.ScaleDesign.worked_example(dilatancy_slope=a)
        model = scaleup.model_operating_point(full, d_MODEL, D_MODEL)
        reports[name] = scaleup.compare(full, model, cells=cells, name=f"{name} (dilatancy constant a = {a:g})")
    out = Path(args.out)
    csv = scaleup.write_csv(out / "scaleup.csv", reports, comm)
    h5 = scaleup.write_hdf5(out / "scaleup.h5", reports, comm)
    if comm.rank != 0:
        return
    full = next(iter(reports.values())).full
    print(
        f"scale-up worked example (MODELS 6, Table 6.1): DP/L = {full.pressure_gradient:g} Pa/m "
        f"against fluidisation (rho_s - rho_g)(1 - eps_min) g = {full.fluidisation_gradient(full.eps_min):.5g} "
        f"Pa/m in the plug"
    )
    for rep in reports.values():
        print()
        print(rep)
    png = out / "scaleup.png"
    plot(reports, png)
    print()
    print(f"  wrote {csv}, {h5}, {png}")


#: The ratios the chart shows: (label, table quantity).
CHART = [
    ("v_s", "solids velocity v_s (mass mean)"),
    ("DP/L", "gas pressure gradient DP/L"),
    ("chi", "chi = DP/(L (rho_s-rho_g) g (1-eps)) (T6.14)"),
    ("I band", "band inertial number I (solve, uniform equivalent)"),
    ("band/d", "shear band width (solve) / d"),
    ("eps band", "porosity band mean (solve)"),
    ("U plug", "gas U rel. solids, plug (Ergun)"),
    ("Re_p max", "Re_p max (solve)"),
    ("gas mean", "gas superficial velocity, section mean (lab)"),
    ("bypass", "bypass fraction (solve)"),
    ("t wall/centre", "gas residence time ratio wall/centre (solve)"),
]


def plot(reports, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(10, 4.5))
    x = np.arange(len(CHART))
    width = 0.8 / len(reports)
    for k, (name, rep) in enumerate(reports.items()):
        rows = {r.quantity: r for r in rep.table()}
        ax.bar(x + (k - (len(reports) - 1) / 2) * width, [rows[q].ratio for _, q in CHART], width, label=rep.name)
    rep = next(iter(reports.values()))
    scale = rep.model.D / rep.full.D
    for value, text, style in (
        (1.0, "1 (kept)", "-"),
        (scale**0.5, "sqrt(D_m/D_f) (Froude)", "--"),
        (scale**2, "(d_m/d_f)^2 (Darcy)", ":"),
    ):
        ax.axhline(value, color="k", lw=0.8, ls=style, label=text)
    ax.set(
        yscale="log",
        xticks=x,
        ylabel="model / full scale",
        title="Scale-up of the worked example (MODELS 6): model-scale over full-scale values",
    )
    ax.set_xticklabels([label for label, _ in CHART], rotation=30, ha="right")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
