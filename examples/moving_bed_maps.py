"""Gas maldistribution in a moving bed with countercurrent gas (MODELS 5;
thesis Figs 5.4-5.10).

    python examples/moving_bed_maps.py [--out results/moving_bed] [--quick] [--fresh] [--sweep-file F]

Scene: the moving-bed solids of thesis Table 5.1 (d = 1 mm, rho_s 1000,
linear mu(I) mu_0 = 1, b_mu = 2, eps = 0.36 + 5 I), gas rho_g 1, eta_g
1e-5 Pa s, bed length L = 1000 d, a slot of half-width b (or a pipe of
radius R = b) with a Coulomb wall just above mu_0
(granular.scenes.moving_bed.DEFAULT_WALL_FRICTION).

Numbers: the solids Froude number Fr_s = w_s_mean / sqrt(g d), the gas
pressure gradient DP' = DP rho_g d^3 / (L eta_g^2) and the gas Reynolds
number Re_g = rho_g U_mean d / eta_g, U_mean the section-mean (lab-frame)
superficial gas velocity, imposed as the gas flow rate U_mean * area.

Charts (moving_bed_maps.png):
  (a) bypass over (Fr_s, DP'), slot of b = 20 d; (b) over (Fr_s, Re_g);
  (c) over (Fr_s, DP') in a pipe of R = 20 d. Each map marks the points
      refused as fluidised (x), out of reach (squares: below the smallest
      flow the wall admits) and with the gas running down at the centre
      (dots, no bypass drawn), and draws two boundaries found by bisection
      in DP/L at each Fr_s: where the solver starts refusing the bed
      (solid: fluidised, or, near fluidisation, the nearly weightless wall
      layer raising the slowest flow the wall admits) and where the gas starts rising at the centre
      (dashed). On (b) a gas flow needing more DP/L than the solver admits
      counts as fluidised;
  (d) bypass against b/d for several Re_g and DP' (Fr_s = 2, so that the
      wide channels stay above the smallest flow their wall admits), at
      Fr_s = 0.5, and for a rate-dependent wall law
      (mu_w = 1.3 v'/(0.02 + v')) at Fr_s = 0.5 and 2;
  (e) narrow channels: the width of the sheared (I > 0) wall band against
      b/d for three Coulomb walls, with its closed form (below) and one
      grain diameter marked;
  (f)-(i) gas RTDs against the wall friction (with the fixed bed at the
      same gas flow), Fr_s, DP' and b/d.
The closed form of (e): in the plug tau/p < mu_0; in the band the local
weight rho_s phi g - DP/L falls with the dilatancy, s = tau/p - mu_0 obeys
p ds/dx = w_c - k s (w_c = rho_s phi_max g - DP/L, k = rho_s g a / b_mu),
and the band is b Lambda / (1 + Lambda) with
Lambda = -(w_c / (mu_0 k)) ln(1 - k (mu_w - mu_0) / w_c): proportional to
b, so that it is thinner than a grain for b/d < (1 + Lambda) / Lambda
(to leading order in mu_w - mu_0, b (1 - mu_0/mu_w)).

Printed wall law (section "printed_wall_law" of the JSON): thesis Table 5.1
prints mu_w = 3 (v'/(1 + v'))^5. With no friction at rest it holds the bed
only at large slips: the slowest state is a plug at v' = (zeta/2 - 1) c,
Fr_s = v' sqrt(phi_max g' b / (mu_w(v') g d)), and a wall band needs
mu_w(v') > mu_0. The example finds, by bisection on the solver's refusals,
the range of Fr_s it admits for b = 20 d and 100 d (at DP' = 2e4 and 2.9e4,
the latter just below where the solver refuses), the onset of the band and
the bypass across that range, next to those closed forms.

Writes to --out: moving_bed_maps.png, moving_bed_maps.json (every number)
and moving_bed_sweep.h5 (or --sweep-file), the granular.study.Sweep file of
the map, width and boundary cases (their diagnostics and errors, no
profiles). The sweep deals the cases out among the ranks under mpirun and
resumes from its file: cases already in it are not solved again (pass
--fresh after changing the code; a file made with other fixed inputs, see
sweep_inputs(), or another granular version is refused). The RTDs and the printed-law bisections
are few, fast solves on rank 0.
"""

import argparse
import json
import math
from pathlib import Path

import numpy as np
from mpi4py import MPI

import granular
from granular.rheology import SaturatingWallFriction
from granular.scenes.moving_bed_rtd import fixed_bed_rtd, residence_time_distribution
from granular.study import Sweep

D = 1e-3
L = 1000 * D
G_EARTH = 9.81
MAP_WIDTH = 20  # b/d of the maps: its Coulomb wall admits slow beds
MAP_WALL = 1.05
#: Named wall laws of the cases (a float is a Coulomb wall friction).
WALLS = {
    # thesis Table 5.1 as printed: mu_w_inf 3, c_w 1, zeta 5
    "printed": SaturatingWallFriction(3.0, 1.0, 5.0),
    # rate dependent, holding mu_0 = 1 at small slips v' ~ 0.07
    "rate": SaturatingWallFriction(1.3, 0.02, 1.0),
}
SWEEP_FILE = "moving_bed_sweep.h5"
#: Relative width in DP/L at which the bisections of boundaries() stop.
BOUNDARY_TOLERANCE = 1e-7


def bed(b_d, wall=MAP_WALL, geometry="slot", cells=200):
    return granular.MovingBed(
        half_width=b_d * D, wall=WALLS[wall] if isinstance(wall, str) else wall, geometry=geometry, cells=cells
    )


def area(b):
    return 2 * b.half_width if b.geometry == "slot" else math.pi * b.half_width**2


def reynolds_of(b, gas_flow_rate):
    """Re_g of a gas flow rate: rho_g U_mean d / eta_g, U_mean = flow / area."""
    return b.gas.rho_g * (gas_flow_rate / area(b)) * b.gas.d / b.gas.eta_g


def flow_of(b, reynolds):
    return reynolds * b.gas.eta_g / (b.gas.rho_g * b.gas.d) * area(b)


def classify(error):
    """The state of a refused solve from its error ("Type: message")."""
    if error.startswith(("SolverError", "ClosureLimitError")) and "fluidis" in error:
        return "fluidised"
    if error.startswith("NegativeSlipError") or "out of reach" in error:
        return "out_of_reach"  # below (or beyond) the flows the wall admits
    return "failed"  # anything else: reported, never expected


def yield_band(r):
    """Distance from the wall to the first face that shears (I > 0)."""
    y, I = r["x"], r["I"]
    return float(y[-1] - y[int(np.argmax(I > 0))]) if np.any(I > 0) else 0.0


def boundaries(b, froude):
    """At this Fr_s, by bisection in DP/L: where the solver starts refusing
    the bed as fluidised, and where the gas starts rising at the centre;
    with the Re_g of the section just on the solved side of each (NaN where
    there is none)."""

    def state(G):
        try:
            r = b.solve(froude=froude, pressure_gradient=G)
        except (granular.SolverError, ValueError) as err:
            return classify(f"{type(err).__name__}: {err}"), None
        return ("reverses" if r.diagnostics["gas_reverses_at_centre"] else "rises"), r.diagnostics

    def bisect(lo, hi, upper):  # state(lo) not in upper, state(hi) in upper
        while hi - lo > BOUNDARY_TOLERANCE * hi:
            mid = 0.5 * (lo + hi)
            if state(mid)[0] in upper:
                hi = mid
            else:
                lo = mid
        return lo, hi

    hi = b.material.rho_p * b.material.phi_max * b.g  # the packed bed's weight: nothing stands above it
    if state(hi)[0] != "fluidised":
        raise granular.SolverError(f"moving bed: not refused as fluidised at DP/L = {hi:.6g} Pa/m")
    # Near fluidisation the weightless wall layer may also raise the slowest
    # flow the wall admits above this Fr_s: the top edge is where the solver
    # starts refusing for either reason.
    below, fluid = bisect(0.0, hi, {"fluidised", "out_of_reach"})
    out = {
        "fluidisation_gradient": fluid,
        "fluidisation_reynolds": math.nan,
        "zero_centre_gradient": math.nan,
        "zero_centre_reynolds": math.nan,
    }
    kind, d = state(below)
    if d is not None:
        out["fluidisation_reynolds"] = reynolds_of(b, d["gas_flow_rate"])
    if kind == "rises":
        lo, hi = bisect(0.0, below, {"rises"})
        kind_lo, _ = state(lo)
        if kind_lo == "reverses":  # not the edge of the reachable flows
            out["zero_centre_gradient"] = hi
            out["zero_centre_reynolds"] = reynolds_of(b, state(hi)[1]["gas_flow_rate"])
    return out


def run_case(kind, geometry, b_d, wall, froude, pressure_gradient, reynolds, cells):
    """One sweep case: a solve ("point") or the boundaries at one Fr_s."""
    b = bed(b_d, wall, geometry, cells)
    if kind == "boundaries":
        return granular.Result({}, diagnostics=boundaries(b, froude))
    if reynolds is not None:
        r = b.solve(froude=froude, gas_flow_rate=flow_of(b, reynolds))
    else:
        r = b.solve(froude=froude, pressure_gradient=pressure_gradient)
    diag = dict(r.diagnostics)
    diag.update(
        reynolds_gas=reynolds_of(b, diag["gas_flow_rate"]),
        yield_band_width=yield_band(r),
        wall_friction=float(r["tau"][-1]) / diag["pressure"],
        gas_rises_anywhere=bool(np.max(r["gas_interstitial_velocity"]) > 0),
    )
    return granular.Result({}, diagnostics=diag, meta=r.meta)


def sweep_inputs():
    """The fixed inputs that determine every sweep case besides its
    parameters (granular.study.Sweep's ``inputs``): the bed's material,
    friction law, gas, grid grading and gravity (MovingBed's defaults), the
    grain diameter the widths are counted in, the named wall laws and the
    bisection tolerance. Resuming a sweep file made with other ones is
    refused."""
    scene = bed(MAP_WIDTH).describe()
    per_case = ("geometry", "half_width", "wall", "cells")  # the case parameters set these
    return {
        "scene": {k: v for k, v in scene.items() if k not in per_case},
        "grain_diameter": D,
        "walls": WALLS,
        "boundary_tolerance": BOUNDARY_TOLERANCE,
    }


def point(
    geometry="slot",
    b_d=MAP_WIDTH,
    wall=MAP_WALL,
    froude=0.5,
    pressure_gradient=None,
    reynolds=None,
    cells=200,
    kind="point",
):
    return {
        "kind": kind,
        "geometry": geometry,
        "b_d": float(b_d),
        "wall": wall,
        "froude": float(froude),
        "pressure_gradient": None if pressure_gradient is None else float(pressure_gradient),
        "reynolds": None if reynolds is None else float(reynolds),
        "cells": int(cells),
    }


def clean(x):
    """JSON-ready: NumPy to Python, non-finite numbers to None."""
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [clean(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


# -- studies ------------------------------------------------------------------
class Plan:
    """The sweep cases of every study, each case once."""

    def __init__(self):
        self.cases = {}

    def add(self, case):
        key = granular.study.case_key(case)
        self.cases.setdefault(key, case)
        return key


def map_cases(plan, axis, values, froudes, geometry, cells):
    keys = [[plan.add(point(geometry, froude=F, cells=cells, **{axis: v})) for v in values] for F in froudes]
    bounds = [plan.add(point(geometry, froude=F, cells=cells, kind="boundaries")) for F in froudes]
    return keys, bounds


def map_table(rows, keys, bounds, axis, values, froudes, geometry, scale):
    def row_state(row):
        if row["status"] != "ok":
            return classify(row["error"])
        return "reverses" if row["gas_reverses_at_centre"] else "solved"

    grid = [[rows[k] for k in line] for line in keys]
    state = [[row_state(r) for r in line] for line in grid]

    def field(name):
        return [[r.get(name) if r["status"] == "ok" else None for r in line] for line in grid]

    bound = [rows[k] for k in bounds]
    out = {
        "geometry": geometry,
        "b_d": MAP_WIDTH,
        "wall_friction": MAP_WALL,
        "froude": list(froudes),
        axis: list(values),
        "state": state,
        # Where the gas runs down at the centre "excess over uniform" has
        # no meaning: no bypass there (bypass_fraction_raw keeps it).
        "bypass": [
            [r["bypass_fraction"] if s == "solved" else None for r, s in zip(line, sl)] for line, sl in zip(grid, state)
        ],
        "bypass_fraction_raw": field("bypass_fraction"),
        "reynolds_gas": field("reynolds_gas"),
        "pressure_gradient_solved": field("pressure_gradient"),
        "fluidisation_margin": field("fluidisation_margin"),
        "porosity_wall": field("porosity_wall"),
        "Re_p_max": field("Re_p_max"),
        "error": [[r["error"] for r in line] for line in grid],
        "boundaries": {
            "froude": list(froudes),
            **{
                name: [math.nan if r["status"] != "ok" or r.get(name) is None else float(r[name]) for r in bound]
                for name in (
                    "fluidisation_gradient",
                    "fluidisation_reynolds",
                    "zero_centre_gradient",
                    "zero_centre_reynolds",
                )
            },
            "error": [r["error"] for r in bound],
        },
    }
    b = out["boundaries"]
    b["fluidisation_dp_prime"] = [g * scale for g in b["fluidisation_gradient"]]
    b["zero_centre_dp_prime"] = [g * scale for g in b["zero_centre_gradient"]]
    if axis == "pressure_gradient":
        out["dp_prime"] = [g * scale for g in values]
    # The gradient at which each solved section's own wall porosity would
    # fluidise ((rho_s - rho_g)(1 - eps_wall) g): where the solver refuses it.
    out["wall_fluidisation_dp_prime"] = [
        [None if m is None or G is None or not math.isfinite(m) else m * G * scale for m, G in zip(ml, gl)]
        for ml, gl in zip(out["fluidisation_margin"], out["pressure_gradient_solved"])
    ]
    return out


def rtd_family(label_beds, points=600):
    """RTDs of several sections on one time grid (four times the slowest
    streamtube's L/w_g)."""
    solved, refused = {}, {}
    for label, (b, kw) in label_beds.items():
        try:
            solved[label] = (b, b.solve(**kw))
        except (granular.SolverError, ValueError) as err:
            refused[label] = {"error": f"{type(err).__name__}: {err}", **kw}
    slowest = max(
        (
            float(np.max(L / r["gas_interstitial_velocity"]))
            for _, r in solved.values()
            if np.all(r["gas_interstitial_velocity"] > 0)
        ),
        default=1.0,
    )
    t = np.linspace(0.0, 4.0 * slowest, points)
    out = {"t": t, "curves": {}}
    for label, (b, r) in solved.items():
        d = r.diagnostics
        entry = {
            "bypass": d["bypass_fraction"],
            "gas_flow_rate": d["gas_flow_rate"],
            "reynolds_gas": reynolds_of(b, d["gas_flow_rate"]),
            "froude": d["froude"],
            "pressure_gradient": d["pressure_gradient"],
            "b_d": b.half_width / D,
        }
        try:
            rtd = residence_time_distribution(r, L, t=t)
            entry.update(E=rtd["E"], mean=rtd["mean"], void_time=rtd["void_time"])
        except ValueError as err:  # the gas runs down somewhere: no RTD
            entry["error"] = str(err)
        out["curves"][label] = entry
    out["refused"] = refused
    return out


def printed_wall_law(b_d, G, cells):
    """The Fr_s range the printed wall law admits at DP/L = G, by bisection
    on the solver's refusals, against the closed forms of a plug."""
    law = WALLS["printed"]
    b = bed(b_d, "printed", cells=cells)
    m = b.material
    mu_inf, c, zeta = (law.as_dict()[k] for k in ("mu_inf", "c", "zeta"))
    g_eff = b.g - G / (m.rho_p * m.phi_max)  # a plug: uniform phi_max

    def plug_froude(v):  # slot: tau_w = rho_s phi_max g' b, p = tau_w / mu_w(v)
        return v * math.sqrt(m.phi_max * g_eff * b.half_width / float(law.friction(v))) / math.sqrt(b.g * m.d)

    v_star = (zeta / 2 - 1) * c  # d/dv [ln v - ln mu_w(v) / 2] = 0
    q = (m.mu_0 / mu_inf) ** (1 / zeta)
    v_0 = c * q / (1 - q)  # mu_w(v_0) = mu_0: the wall starts to shear the bed

    def solve(F):
        try:
            return b.solve(froude=F, pressure_gradient=G)
        except (granular.SolverError, ValueError) as err:
            return err

    def bisect(lo, hi, good):  # good(lo) != good(hi)
        glo = good(lo)
        while hi - lo > 1e-5 * hi:
            mid = math.sqrt(lo * hi)
            if good(mid) == glo:
                lo = mid
            else:
                hi = mid
        return lo, hi

    def ok(F):
        return isinstance(solve(F), granular.Result)

    scan = np.geomspace(0.5, 200.0, 80)
    flags = [ok(F) for F in scan]
    out = {
        "b_d": b_d,
        "pressure_gradient": G,
        "dp_prime": G * b.gas.rho_g * D**3 / b.gas.eta_g**2,
        "wall_law": law.as_dict(),
        "closed_form": {
            "plug_slip_at_slowest": v_star,
            "plug_froude_slowest": plug_froude(v_star),
            "wall_friction_at_slowest": float(law.friction(v_star)),
            "slip_where_wall_reaches_mu_0": v_0,
            "plug_froude_at_band_onset": plug_froude(v_0),
        },
        "refused_at_froude_1": str(solve(1.0)),
    }
    if not any(flags):
        out["admitted"] = None
        return out
    i = flags.index(True)
    j = i
    while j + 1 < len(flags) and flags[j + 1]:
        j += 1
    lowest = bisect(scan[i - 1], scan[i], ok)[1] if i > 0 else scan[0]
    highest = bisect(scan[j], scan[j + 1], ok)[0] if j + 1 < len(scan) else scan[-1]

    def sheared(F):
        r = solve(F)
        return isinstance(r, granular.Result) and r.diagnostics["shear_band_width"] > 0

    onset = bisect(lowest, highest, sheared)[1] if sheared(highest) and not sheared(lowest) else math.nan
    samples = []
    for F in np.geomspace(lowest, highest, 9):
        r = solve(F)
        if not isinstance(r, granular.Result):  # the admitted range has a gap
            samples.append({"froude": float(F), "error": str(r)})
            continue
        d = r.diagnostics
        samples.append(
            {
                "froude": float(F),
                "bypass": d["bypass_fraction"],
                "shear_band_width_d": d["shear_band_width"] / D,
                "porosity_wall": d["porosity_wall"],
                "slip": d["slip_velocity"] / math.sqrt(d["pressure"] / m.rho_p),
                "wall_friction": float(r["tau"][-1]) / d["pressure"],
                "reynolds_gas": reynolds_of(b, d["gas_flow_rate"]),
                "gas_rises_anywhere": bool(np.max(r["gas_interstitial_velocity"]) > 0),
            }
        )
    out["admitted"] = {
        "lowest_froude": lowest,
        "highest_froude": highest,
        "band_onset_froude": onset,
        "lowest_over_closed_form": lowest / plug_froude(v_star),
        "onset_over_closed_form": onset / plug_froude(v_0),
        "samples": samples,
        "gas_rises_anywhere": any(s.get("gas_rises_anywhere", False) for s in samples),
    }
    return out


def band_closed_form(m, mu_w, G, g=G_EARTH):
    """Band width over b of a Coulomb wall in the slot (see the docstring)."""
    wc = m.rho_p * m.phi_max * g - G
    k = m.rho_p * g * m.dilatancy_slope / m.b_mu
    lam = -(wc / (m.mu_0 * k)) * math.log(1 - k * (mu_w - m.mu_0) / wc)
    return lam / (1 + lam)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/moving_bed")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="coarse maps, 50 cells (about 8 s; the full run about 50 s "
        "on one core, less when it resumes its sweep file)",
    )
    ap.add_argument("--fresh", action="store_true", help="start the sweep file afresh (no resuming)")
    ap.add_argument("--sweep-file", default=None, help=f"the sweep's HDF5 file (default OUT/{SWEEP_FILE})")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    sweep_path = out / SWEEP_FILE if args.sweep_file is None else Path(args.sweep_file)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        if args.fresh and sweep_path.exists():
            sweep_path.unlink()
    comm.Barrier()

    quick = args.quick
    cells = 50 if quick else 400
    froudes = np.geomspace(0.1, 5.0, 4 if quick else 14).tolist()
    gradients = np.linspace(0.0, 3200.0, 5 if quick else 17).tolist()
    reynolds = np.geomspace(0.01, 20.0, 5 if quick else 23).tolist()
    widths = [5, 20, 50, 100] if quick else [5, 10, 20, 35, 50, 75, 100, 150, 200]
    width_reynolds = [3.0, 6.0, 9.0]
    width_gradients = [1500.0, 2000.0, 2700.0]
    band_walls = [1.02, 1.05, 1.10]

    plan = Plan()
    maps = {
        "slot_pressure_gradient": ("pressure_gradient", gradients, "slot"),
        "slot_reynolds": ("reynolds", reynolds, "slot"),
        "pipe_pressure_gradient": ("pressure_gradient", gradients, "pipe"),
    }
    map_keys = {
        name: map_cases(plan, axis, values, froudes, geom, cells) for name, (axis, values, geom) in maps.items()
    }
    width_keys = {
        "reynolds": {
            Re: [plan.add(point(b_d=w, froude=2.0, reynolds=Re, cells=cells)) for w in widths] for Re in width_reynolds
        },
        "dp_prime": {
            G: [plan.add(point(b_d=w, froude=2.0, pressure_gradient=G, cells=cells)) for w in widths]
            for G in width_gradients
        },
        "rate_wall": {
            F: [plan.add(point(b_d=w, wall="rate", froude=F, pressure_gradient=2000.0, cells=cells)) for w in widths]
            for F in (0.5, 2.0)
        },
        "coulomb_froude_0.5": [
            plan.add(point(b_d=w, froude=0.5, pressure_gradient=2000.0, cells=cells)) for w in widths
        ],
        "band": {
            mw: [plan.add(point(b_d=w, wall=mw, froude=2.0, pressure_gradient=2000.0, cells=cells)) for w in widths]
            for mw in band_walls
        },
    }
    sweep = Sweep(run_case, list(plan.cases.values()), sweep_path, comm=comm, progress=not quick, inputs=sweep_inputs())
    table = sweep.run()
    if comm.rank != 0:
        return
    # Missing values (diagnostics of failed cases, unused parameters) as None.
    rows = {
        k: {c: (None if isinstance(v, float) and math.isnan(v) else v) for c, v in row.items()}
        for k, row in zip(sweep.keys, table.to_dict("records"))
    }
    gas = bed(MAP_WIDTH).gas
    scale = gas.rho_g * D**3 / gas.eta_g**2  # DP' per Pa/m
    m = bed(MAP_WIDTH).material

    data = {
        "length": L,
        "d": D,
        "cells": cells,
        "dp_prime_per_pa_m": scale,
        "map_width_d": MAP_WIDTH,
        "map_wall_friction": MAP_WALL,
    }
    for name, (axis, values, geom) in maps.items():
        data[name] = map_table(rows, *map_keys[name], axis, values, froudes, geom, scale)

    def series(keys, name):
        return [rows[k][name] if rows[k]["status"] == "ok" else None for k in keys]

    def states(keys):
        return [
            ("reverses" if rows[k]["gas_reverses_at_centre"] else "solved")
            if rows[k]["status"] == "ok"
            else classify(rows[k]["error"])
            for k in keys
        ]

    def bypass_series(keys):
        return [
            rows[k]["bypass_fraction"] if rows[k]["status"] == "ok" and not rows[k]["gas_reverses_at_centre"] else None
            for k in keys
        ]

    data["bypass_against_width"] = {
        "widths_d": widths,
        "froude": 2.0,
        "wall_friction": MAP_WALL,
        "reynolds": {str(Re): bypass_series(k) for Re, k in width_keys["reynolds"].items()},
        "reynolds_pressure_gradient": {
            str(Re): series(k, "pressure_gradient") for Re, k in width_keys["reynolds"].items()
        },
        "dp_prime": {str(G * scale): bypass_series(k) for G, k in width_keys["dp_prime"].items()},
        "rate_wall": {
            "law": WALLS["rate"].as_dict(),
            "pressure_gradient": 2000.0,
            "froude": {str(F): bypass_series(k) for F, k in width_keys["rate_wall"].items()},
            "wall_friction": {str(F): series(k, "wall_friction") for F, k in width_keys["rate_wall"].items()},
            "shear_band_width_d": {
                str(F): [None if v is None else v / D for v in series(k, "yield_band_width")]
                for F, k in width_keys["rate_wall"].items()
            },
        },
        "coulomb_froude_0.5": bypass_series(width_keys["coulomb_froude_0.5"]),
        "states": {
            name: states(k)
            for name, k in (
                *((f"reynolds {Re:g}", k) for Re, k in width_keys["reynolds"].items()),
                *((f"dp_prime {G * scale:.4g}", k) for G, k in width_keys["dp_prime"].items()),
                *((f"rate_wall froude {F:g}", k) for F, k in width_keys["rate_wall"].items()),
                ("coulomb_froude_0.5", width_keys["coulomb_froude_0.5"]),
            )
        },
    }
    band = {"widths_d": widths, "froude": 2.0, "pressure_gradient": 2000.0, "walls": {}}
    for mw, keys in width_keys["band"].items():
        frac = band_closed_form(m, mw, 2000.0)
        band["walls"][str(mw)] = {
            "yield_band_width_d": [None if v is None else v / D for v in series(keys, "yield_band_width")],
            "shear_band_width_99_d": [None if v is None else v / D for v in series(keys, "shear_band_width")],
            "closed_form_d": [frac * w for w in widths],
            "closed_form_over_b": frac,
            "leading_order_over_b": 1 - m.mu_0 / mw,
            "width_below_which_band_is_thinner_than_a_grain_d": 1 / frac,
            "porosity_wall": series(keys, "porosity_wall"),
            "porosity_wall_closed_form": 1 - m.phi_max + m.dilatancy_slope * (mw - m.mu_0) / m.b_mu,
            "bypass": bypass_series(keys),
        }
    data["narrow_channels"] = band

    # RTDs: few solves, all on this rank.
    def rb(**kw):
        return bed(kw.pop("b_d", MAP_WIDTH), kw.pop("wall", MAP_WALL), cells=cells), kw

    rtd = {
        "wall_friction": rtd_family(
            {f"mu_w {mw:.2f}": rb(wall=mw, froude=0.5, pressure_gradient=2000.0) for mw in (1.02, 1.05, 1.10)}
        ),
        "froude": rtd_family({f"Fr_s {F:g}": rb(froude=F, pressure_gradient=2000.0) for F in (0.1, 0.5, 1.0, 2.0)}),
        "dp_prime": rtd_family(
            {f"DP' {G * scale:.3g}": rb(froude=0.5, pressure_gradient=G) for G in (1000.0, 1500.0, 2000.0, 2500.0)}
        ),
        "width": rtd_family({f"b = {w} d": rb(b_d=w, froude=2.0, pressure_gradient=2000.0) for w in widths}),
    }
    ref = rtd["wall_friction"]["curves"][f"mu_w {MAP_WALL:.2f}"]
    fixed = fixed_bed_rtd(bed(MAP_WIDTH, cells=cells), ref["gas_flow_rate"], L, rtd["wall_friction"]["t"])
    rtd["wall_friction"]["fixed_bed"] = {"E": fixed["E"], "mean": fixed["mean"], "gas_flow_rate": ref["gas_flow_rate"]}
    data["rtd"] = rtd
    data["printed_wall_law"] = [printed_wall_law(w, G, cells) for w in (20, 100) for G in (2000.0, 2900.0)]

    (out / "moving_bed_maps.json").write_text(json.dumps(clean(data)))
    plot(clean(data), out / "moving_bed_maps.png")
    report(data, out, sweep_path)


def report(data, out, sweep_path):
    def count(states, s):
        return sum(x == s for line in states for x in line)

    for name, title in (
        ("slot_pressure_gradient", "slot, (Fr_s, DP')"),
        ("slot_reynolds", "slot, (Fr_s, Re_g)"),
        ("pipe_pressure_gradient", "pipe, (Fr_s, DP')"),
    ):
        mp = data[name]
        B = np.array([[np.nan if v is None else v for v in line] for line in mp["bypass"]], dtype=float)
        states = mp["state"]
        head = f"moving bed: b = {MAP_WIDTH} d" if name == "slot_pressure_gradient" else "  map"
        print(
            f"{head}, {title}, L = {data['length'] / D:g} d, {data['cells']} cells: bypass "
            f"{np.nanmin(B):.3g} to {np.nanmax(B):.3g} over {int(np.isfinite(B).sum())} of {B.size} points "
            f"({count(states, 'reverses')} with the gas running down at the centre, "
            f"{count(states, 'fluidised')} fluidised, {count(states, 'out_of_reach')} out of reach, "
            f"{count(states, 'failed')} failed)"
        )
        bd = mp["boundaries"]
        key = "reynolds" if name == "slot_reynolds" else "dp_prime"
        fl = bd["fluidisation_reynolds"] if key == "reynolds" else bd["fluidisation_dp_prime"]
        zc = bd["zero_centre_reynolds"] if key == "reynolds" else bd["zero_centre_dp_prime"]
        label = "Re_g" if key == "reynolds" else "DP'"
        print("    boundaries at Fr_s = " + ", ".join(f"{F:.3g}" for F in bd["froude"]))
        print(f"    fluidisation ({label}): " + ", ".join(_f(v) for v in fl))
        print(f"    gas rises at the centre from ({label}): " + ", ".join(_f(v) for v in zc))
        if key == "dp_prime":
            wf = [v for line in mp["wall_fluidisation_dp_prime"] for v in line if v is not None]
            if wf:
                print(
                    f"    (the solved sections' wall porosity would fluidise only at DP' = "
                    f"{min(wf):.4g} to {max(wf):.4g})"
                )
    bw = data["bypass_against_width"]
    for Re, v in bw["reynolds"].items():
        print(f"  bypass against b/d at Re_g = {float(Re):g} (Fr_s 2): " + _pairs(bw["widths_d"], v))
    for P, v in bw["dp_prime"].items():
        print(f"  bypass against b/d at DP' = {float(P):.4g} (Fr_s 2): " + _pairs(bw["widths_d"], v))
    print(
        "  bypass against b/d, Coulomb wall 1.05, Fr_s 0.5, DP' 2e4: "
        + _pairs(bw["widths_d"], bw["coulomb_froude_0.5"])
    )
    for F, v in bw["rate_wall"]["froude"].items():
        print(f"  bypass against b/d, rate-dependent wall, Fr_s {F}, DP' 2e4: " + _pairs(bw["widths_d"], v))
    nc = data["narrow_channels"]
    for mw, e in nc["walls"].items():
        ratio = [y / c for y, c in zip(e["yield_band_width_d"], e["closed_form_d"]) if y is not None]
        print(
            f"  narrow channels, mu_w {mw}: band = {e['closed_form_over_b']:.4f} b (closed form; leading order "
            f"{e['leading_order_over_b']:.4f} b), solved/closed form {min(ratio):.4f} to {max(ratio):.4f}; "
            f"thinner than a grain for b/d < {e['width_below_which_band_is_thinner_than_a_grain_d']:.3g}; "
            f"bypass " + _pairs(nc["widths_d"], e["bypass"])
        )
    for fam, family in data["rtd"].items():
        print(
            f"  RTD against {fam}: "
            + "; ".join(
                f"{k}: bypass {e['bypass']:.3f}, " + (f"mean {e['mean']:.3g} s" if "mean" in e else "no RTD")
                for k, e in family["curves"].items()
            )
            + (f"; fixed bed {family['fixed_bed']['mean']:.3g} s" if "fixed_bed" in family else "")
        )
    for p in data["printed_wall_law"]:
        cf, a = p["closed_form"], p["admitted"]
        head = f"  printed wall law, b = {p['b_d']} d, DP' = {p['dp_prime']:.3g}:"
        if a is None:
            print(f"{head} admits no Fr_s in 0.5..200")
            continue
        by = [s["bypass"] for s in a["samples"] if "bypass" in s]
        print(
            f"{head} admits Fr_s {a['lowest_froude']:.4g} to {a['highest_froude']:.4g} (closed-form slowest plug "
            f"{cf['plug_froude_slowest']:.4g} at v' = {cf['plug_slip_at_slowest']:g}); band from Fr_s "
            f"{_f(a['band_onset_froude'])} (closed form {cf['plug_froude_at_band_onset']:.4g}, v' = "
            f"{cf['slip_where_wall_reaches_mu_0']:.4g}); bypass {min(by):.3g} to {max(by):.3g}; gas rises "
            f"{'somewhere' if a['gas_rises_anywhere'] else 'nowhere'}"
        )
    print(f"  wrote {out / 'moving_bed_maps.png'}, {out / 'moving_bed_maps.json'}, {sweep_path}")


def _f(v):
    return "-" if v is None or not math.isfinite(v) else f"{v:.4g}"


def _pairs(widths, values):
    return ", ".join(f"{w}: {'-' if x is None else f'{x:.3g}'}" for w, x in zip(widths, values))


def plot(data, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    fig, axes = plt.subplots(3, 3, figsize=(19, 16))
    a, b, c, d, e, f, g, h, i = axes.ravel()
    for ax, name, axis, label in (
        (a, "slot_pressure_gradient", "dp_prime", "DP' = DP rho_g d^3 / (L eta_g^2)"),
        (b, "slot_reynolds", "reynolds", "Re_g = rho_g U_mean d / eta_g"),
        (c, "pipe_pressure_gradient", "dp_prime", "DP' = DP rho_g d^3 / (L eta_g^2)"),
    ):
        mp = data[name]
        F, Y = np.array(mp["froude"]), np.array(mp[axis])
        B = np.array([[np.nan if v is None else v for v in line] for line in mp["bypass"]], dtype=float)
        finite = B[np.isfinite(B) & (B > 0)]
        norm = LogNorm(finite.min(), finite.max()) if finite.size else None
        mesh = ax.pcolormesh(F, Y, B.T, shading="nearest", cmap="viridis", norm=norm)
        fig.colorbar(mesh, ax=ax, label="bypass fraction")
        for state, marker, colour, text in (
            ("fluidised", "x", "0.3", "refused: fluidised"),
            ("out_of_reach", "s", "0.3", "out of reach"),
            ("reverses", ".", "r", "gas down the centre"),
            ("failed", "*", "m", "failed"),
        ):
            pts = [(F[k], Y[j]) for k, line in enumerate(mp["state"]) for j, s in enumerate(line) if s == state]
            if pts:
                ax.scatter(
                    *zip(*pts), marker=marker, c=colour, s=30, label=text, facecolors="none" if marker == "s" else None
                )
        bd = mp["boundaries"]
        fl = bd["fluidisation_reynolds"] if axis == "reynolds" else bd["fluidisation_dp_prime"]
        zc = bd["zero_centre_reynolds"] if axis == "reynolds" else bd["zero_centre_dp_prime"]

        def shown(values):  # a log axis takes no Re_g <= 0 (no upward gas flow at all)
            return [np.nan if v is None or (axis == "reynolds" and v <= 0) else v for v in values]

        ax.plot(bd["froude"], shown(fl), "k-", lw=2, label="fluidisation (refused above)")
        ax.plot(bd["froude"], shown(zc), "w--", lw=2, label="gas rises at the centre above")
        geom = "pipe, R" if mp["geometry"] == "pipe" else "slot, b"
        ax.set(
            xscale="log",
            yscale="log" if axis == "reynolds" else "linear",
            xlabel="solids Froude number Fr_s",
            ylabel=label,
            ylim=(Y.min(), Y.max()),
            title=f"({'abc'[['slot_pressure_gradient', 'slot_reynolds', 'pipe_pressure_gradient'].index(name)]}) "
            f"bypass, {geom} = {mp['b_d']} d, Coulomb wall {mp['wall_friction']}",
        )
        ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    bw = data["bypass_against_width"]
    W = bw["widths_d"]
    for Re, v in bw["reynolds"].items():
        d.plot(W, [np.nan if x is None else x for x in v], "o-", label=f"Re_g = {float(Re):g}")
    for P, v in bw["dp_prime"].items():
        d.plot(W, [np.nan if x is None else x for x in v], ":", lw=1, label=f"DP' = {float(P):.3g}")
    d.plot(W, [np.nan if x is None else x for x in bw["coulomb_froude_0.5"]], "k^--", label="Fr_s 0.5, DP' 2e4")
    for F, v in bw["rate_wall"]["froude"].items():
        d.plot(W, [np.nan if x is None else x for x in v], "s--", label=f"rate-dependent wall, Fr_s {F}, DP' 2e4")
    d.set(
        xscale="log",
        xlabel="b / d",
        ylabel="bypass fraction",
        title="(d) bypass against b/d (wall 1.05, Fr_s 2 unless marked)",
    )
    d.legend(fontsize=7)
    nc = data["narrow_channels"]
    Wn = np.array(nc["widths_d"], dtype=float)
    for mw, ent in nc["walls"].items():
        (line,) = e.plot(Wn, [np.nan if x is None else x for x in ent["yield_band_width_d"]], "o", label=f"mu_w {mw}")
        e.plot(Wn, ent["closed_form_d"], "-", color=line.get_color())
        e.plot(Wn, ent["leading_order_over_b"] * Wn, ":", color=line.get_color())
    e.axhline(1.0, color="k", lw=0.8)
    e.set(
        xscale="log",
        yscale="log",
        xlabel="b / d",
        ylabel="sheared wall band (I > 0) / d",
        title="(e) wall band (I > 0): closed form (line), b (1 - mu_0/mu_w) (dotted)",
    )
    e.legend(fontsize=8)
    for ax, fam, title in (
        (f, "wall_friction", "(f) gas RTD against mu_w (b = 20 d, Fr_s 0.5, DP' 2e4)"),
        (g, "froude", "(g) gas RTD against Fr_s (b = 20 d, DP' 2e4)"),
        (h, "dp_prime", "(h) gas RTD against DP' (b = 20 d, Fr_s 0.5)"),
        (i, "width", "(i) gas RTD against b/d (Fr_s 2, DP' 2e4)"),
    ):
        family = data["rtd"][fam]
        t = np.array(family["t"])
        curves = [np.array(r["E"]) for r in family["curves"].values() if "E" in r]
        for label, r in family["curves"].items():
            if "E" in r:
                ax.plot(t, r["E"], label=f"{label} (bypass {r['bypass']:.3f})")
        if "fixed_bed" in family:
            ax.plot(t, family["fixed_bed"]["E"], "k--", label="fixed bed, same gas flow")
            curves.append(np.array(family["fixed_bed"]["E"]))
        # Show where the curves live: their peaks are narrow next to t_max.
        seen = np.any([E > 1e-3 * E.max() for E in curves], axis=0)
        ax.set(xlabel="t [s]", ylabel="E(t) [1/s]", title=title, xlim=(0.0, 1.1 * t[seen].max()))
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
