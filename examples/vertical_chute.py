"""Fully developed gravity flow down a vertical chute with incompressible
mu(I) (MODELS 2.1, 3, 7 row 1): the plug and its wall shear band.

    python examples/vertical_chute.py [--out results/vertical_chute] [--quick]

Default scene: glass beads in a planar slot of half-width b = 0.02 m (40 d),
Coulomb walls at 28 deg, flow rate Q = 2 Q_min, Q_min being what the shear
zone carries alone (the slip velocity is positive above it). A Coulomb wall
fixes p = tau_w/mu_w, so mu*(y) = mu_w y/b: a rigid plug where mu* < mu_s and
a band sheared ever faster towards the wall. The shear-band width is the
distance from the wall at which (u - u_w)/(u_plug - u_w) reaches 0.99 (and
0.95). It is studied against
  (a) the flow rate: with Coulomb walls Q only sets the slip velocity, the
      band does not change; with no-slip and Navier walls p follows from Q;
  (b) the half-width, b/d = 10..100 (the profile is self-similar in y/b);
  (c) the wall friction angle, 22..32 deg: a Coulomb wall shears the bulk
      only for mu_w > mu_s (20.9 deg) and holds a steady state only for
      mu_w < mu_2 (32.76 deg).
The pipe (radius R = b) has the same mu*(r/R), hence the same band.

Writes to --out: vertical_chute.h5 (the default solve; granular.load reads
it), sweeps.json (the sweep tables, widths in grain diameters) and
vertical_chute.png (profiles and the three sweeps). Runs the same under
mpirun: every rank solves (the 1D solves are serial and take well under a
millisecond), rank 0 writes and reports.
"""

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular

MATERIAL, B, ANGLE, FACTOR = "glass_beads", 0.02, 28.0, 2.0


def chute(half_width=B, angle=ANGLE, **kw):
    mu_w = math.tan(math.radians(angle))
    return granular.VerticalChute(MATERIAL, half_width=half_width, wall_friction=mu_w, **{"wall": "coulomb", **kw})


def min_flow_rate(c):
    """Flow rate of the shear zone alone (Coulomb wall): Q - rho A u_w of any
    solve, as the slip velocity only adds a plug flux rho A u_w."""
    for Q in 10.0 ** np.arange(0, 13):
        try:
            r = c.solve(flow_rate=Q)
        except ValueError as err:  # below Q_min: negative slip velocity
            last = err
            continue
        area = 2 * c.half_width if c.geometry == "slot" else math.pi * c.half_width**2
        return Q - c.material.rho_p * c.solid_fraction * area * r.diagnostics["slip_velocity"]
    raise last


def widths(r, d):
    return r.diagnostics["shear_band_width"] / d, r.diagnostics["shear_band_width_95"] / d


def table(runs, d, **columns):
    w = np.array([widths(r, d) for r in runs]).reshape(-1, 2)
    return {
        **{k: list(map(float, v)) for k, v in columns.items()},
        "width_99_d": w[:, 0].tolist(),
        "width_95_d": w[:, 1].tolist(),
    }


def sweeps(quick, d, q_min):
    n = 4 if quick else 25
    factors = np.geomspace(1.05, 20.0, n)
    c = chute()
    flow = {
        "coulomb": table(
            [c.solve(flow_rate=f * q_min) for f in factors], d, flow_rate=factors * q_min, flow_rate_over_min=factors
        ),
        "min_flow_rate": q_min,
    }
    Q = np.geomspace(0.02, 20.0, n) * q_min
    for wall in ("no_slip", "navier"):
        w = chute(wall=wall)
        flow[wall] = table([w.solve(flow_rate=q) for q in Q], d, flow_rate=Q)
    bd = np.linspace(10, 100, 3 if quick else 19)
    runs = []
    for b in bd * d:
        c = chute(half_width=b)
        runs.append(c.solve(flow_rate=FACTOR * min_flow_rate(c)))
    width = table(
        runs, d, b_over_d=bd, plug_edge_from_wall_d=[(b - r.diagnostics["plug_edge"]) / d for b, r in zip(bd * d, runs)]
    )
    deg = np.linspace(22, 32, 4 if quick else 21)
    runs = []
    for a in deg:
        c = chute(angle=a)
        runs.append(c.solve(flow_rate=FACTOR * min_flow_rate(c)))
    friction = table(
        runs, d, wall_friction_deg=deg, plug_edge_from_wall_d=[(B - r.diagnostics["plug_edge"]) / d for r in runs]
    )
    return {"flow_rate": flow, "half_width": width, "wall_friction": friction}


def plot(profiles, tables, material, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d, b_d = material.d, B / material.d
    fig, ((a, bq), (bb, bf)) = plt.subplots(2, 2, figsize=(11, 8.5))
    for label, r, style in profiles:
        x, u = r["y"] / d, r["u"]
        a.plot(np.r_[-x[::-1], x], np.r_[u[::-1], u], style, label=label)
    a.set(
        xlim=(-b_d, b_d),
        ylim=(0, None),
        xlabel="y/d (slot) or r/d (pipe)",
        ylabel="u [m/s]",
        title=f"(a) profiles at one mean velocity (Q = {FACTOR:g} Q_min), b = {b_d:.0f} d",
    )
    a.legend(fontsize=8, loc="lower center")
    flow = tables["flow_rate"]
    for key, label, color in (
        ("coulomb", f"Coulomb {ANGLE:g} deg", "C0"),
        ("no_slip", "no slip", "C1"),
        ("navier", "Navier, lambda = d", "C2"),
    ):
        t = flow[key]
        bq.plot(t["flow_rate"], t["width_99_d"], "o-", color=color, ms=3, label=f"{label}, 0.99")
        bq.plot(t["flow_rate"], t["width_95_d"], "s--", color=color, ms=3, label=f"{label}, 0.95")
    bq.axvline(flow["min_flow_rate"], color="C0", ls=":", lw=0.8)
    bq.text(flow["min_flow_rate"], 0.5, " Q_min (Coulomb)", color="C0", fontsize=8, rotation=90)
    top = max(max(flow[k]["width_99_d"]) for k in ("coulomb", "no_slip", "navier"))
    bq.set(
        xscale="log",
        ylim=(0, 1.3 * top),
        xlabel="flow rate Q [kg/(m s)]",
        ylabel="shear-band width / d",
        title=f"(b) against the flow rate, b = {b_d:.0f} d",
    )
    bq.legend(fontsize=7, ncol=2, loc="upper left")
    for ax, key, x, xlabel, title in (
        (bb, "half_width", "b_over_d", "slot half-width b/d", f"(c) against the width, {ANGLE:g} deg wall"),
        (
            bf,
            "wall_friction",
            "wall_friction_deg",
            "wall friction angle [deg]",
            f"(d) against the wall friction, b = {b_d:.0f} d",
        ),
    ):
        t = tables[key]
        ax.plot(t[x], t["width_99_d"], "o-", ms=3, label="width, level 0.99")
        ax.plot(t[x], t["width_95_d"], "s--", ms=3, label="width, level 0.95")
        ax.plot(t[x], t["plug_edge_from_wall_d"], "k:", label="yield (plug edge) from the wall")
        ax.set(xlabel=xlabel, ylabel="shear-band width / d", title=title, ylim=(0, None))
        ax.legend(fontsize=8)
    for mu, text in ((material.mu_s, "atan mu_s: no shear below"), (material.mu_2, "atan mu_2: no steady state above")):
        bf.axvline(math.degrees(math.atan(mu)), color="grey", lw=0.8)
        bf.text(math.degrees(math.atan(mu)), 0.5, f" {text}", color="grey", fontsize=8, rotation=90)
    bf.set_xlim(20.4, 33.3)
    fig.suptitle(f"Vertical chute, {material.name}, mu(I), d = {d * 1e3:g} mm", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="results/vertical_chute")
    parser.add_argument(
        "--quick", action="store_true", help="small sweeps, for the tests (about 3 s; the full run takes about as long)"
    )
    args, _ = parser.parse_known_args()
    comm, out = MPI.COMM_WORLD, Path(args.out)
    material = granular.materials.get(MATERIAL)
    c = chute()
    d, rho = material.d, material.rho_p * c.solid_fraction
    q_min = min_flow_rate(c)
    Q = FACTOR * q_min
    r = c.solve(flow_rate=Q)
    result = granular.Result(
        **{**r.to_dict(), "diagnostics": {**r.diagnostics, "min_flow_rate": q_min, "flow_rate_over_min": FACTOR}}
    )
    h5 = result.save(out / "vertical_chute.h5", comm=comm)
    mean_u = Q / (2 * rho * B)
    pipe = chute(geometry="pipe").solve(flow_rate=rho * math.pi * B**2 * mean_u)
    profiles = [
        (f"slot, Coulomb {ANGLE:g} deg", r, "C0-"),
        ("slot, no slip", chute(wall="no_slip").solve(flow_rate=Q), "C1-"),
        ("slot, Navier, lambda = d", chute(wall="navier").solve(flow_rate=Q), "C2-"),
        (f"pipe, Coulomb {ANGLE:g} deg", pipe, "C3--"),
    ]
    tables = sweeps(args.quick, d, q_min)

    if comm.Get_rank() == 0:
        out.mkdir(parents=True, exist_ok=True)
        tmp = out / f"sweeps.json.tmp-{os.getpid()}"
        tmp.write_text(json.dumps({"material": MATERIAL, "d": d, "scene": c.describe(), **tables}, indent=1))
        tmp.replace(out / "sweeps.json")
        plot(profiles, tables, material, out / "vertical_chute.png")
        g = r.diagnostics
        w99, w95 = widths(r, d)
        print(
            f"vertical chute: {MATERIAL}, slot b = {B / d:.0f} d, Coulomb wall {ANGLE:g} deg, "
            f"Q = {Q:.4g} kg/(m s) = {FACTOR:g} Q_min"
        )
        print(
            f"  shear band {w99:.3f} d (0.99) / {w95:.3f} d (0.95), plug edge {(B - g['plug_edge']) / d:.3f} d "
            f"from the wall; slip velocity {g['slip_velocity']:.4g} m/s, plug {g['plug_velocity']:.4g} m/s, "
            f"p = {g['pressure']:.4g} Pa"
        )
        for label, s, _ in profiles[1:]:
            w = widths(s, d)
            print(
                f"  {label}: shear band {w[0]:.3f} d / {w[1]:.3f} d, slip velocity "
                f"{s.diagnostics['slip_velocity']:.4g} m/s, p = {s.diagnostics['pressure']:.4g} Pa"
            )
        t, f = tables["half_width"], tables["wall_friction"]
        print(
            f"  width (0.99): {t['width_99_d'][0]:.3g} d at b = {t['b_over_d'][0]:g} d to "
            f"{t['width_99_d'][-1]:.3g} d at b = {t['b_over_d'][-1]:g} d; {f['width_99_d'][0]:.3g} d at "
            f"{f['wall_friction_deg'][0]:g} deg to {f['width_99_d'][-1]:.3g} d at "
            f"{f['wall_friction_deg'][-1]:g} deg; -> {h5}, sweeps.json, vertical_chute.png in {out}"
        )


if __name__ == "__main__":
    main()
