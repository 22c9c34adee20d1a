"""granular.MovingBed against an independent implementation of the same
problem (MODELS 5), written from the equations in NumPy/SciPy:
benchmarks/moving_bed/reference_moving_bed.py.

Both work on the same discretisation: the same faces (wall-graded tanh
grid), 5-point Gauss-Legendre per cell split at the plug edge for the
velocity and the flow rate, trapezoidal section means. They differ in how
the stress is found: the reference has it in closed form (the linear mu(I)
and dilatancy make the stress equation linear beyond the plug edge), the
native solver integrates it by RK4 on a table of 4n uniform steps, h_t =
b/(4n), with cubic Hermite interpolation between table points. So the two
agree not to round-off but to the table's error, which is O(h_t^2), from
the plug edge: there the stress's second derivative jumps, by J = k w0 c
(k = rho_s g a/(b_mu p) the decay rate of the sheared layer, w0 the
plug's body force rho_s phi_max g - DP/L, c = 1 slot, 1/2 pipe). The RK4
step across the edge integrates the kinked slope with Simpson's weights,
missing by up to J h_t^2/24 (once: the error does not accumulate), and the
Hermite interpolant of that table interval misses by the same order. In
the porosity, phi = phi_max - a (tau/p - mu_0)/b_mu, that is
(k/(rho_s g)) J h_t^2/24 = theta/24 with
    theta = (k h_t)^2 w0 c / (rho_s g),
and the velocity, gas flux, pressure, slip and bypass inherit it. The
tests allow 0.5 theta; over the points below and others (band widths 0.01
to 0.9 b, k b from 4 to 150) on 50 to 1600 cells the largest disagreement
was 0.12 theta. It is a check that can fail: changing any one constant of
the reference by 1e-4 to 1e-3 (mu_0, b_mu, a, eps_min, g, the grading,
eta_g, rho_g) takes most of these points beyond it, by factors of 10 to
5000.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import granular
from granular.scenes import moving_bed as scene

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks" / "moving_bed"))
import reference_moving_bed as ref  # noqa: E402

B = 0.02  # 20 d

# (geometry, Fr_s, DP/L [Pa/m], mu_w, what the point exercises)
POINTS = [
    ("slot", 0.5, 2000.0, 1.05, "narrow wall band"),
    ("slot", 0.5, 0.0, 1.05, "no gas: dragged down"),
    ("slot", 1.0, 2900.0, 1.13, "wide band, 0.28 b"),
    ("slot", 2.0, 1200.0, 0.95, "rigid plug (mu_w < mu_0)"),
    ("pipe", 0.5, 2000.0, 1.05, "narrow wall band"),
    ("pipe", 0.5, 0.0, 1.05, "no gas: dragged down"),
    ("pipe", 1.0, 2900.0, 1.13, "wide band, 0.90 b"),
    ("pipe", 0.3, 1500.0, 1.1, "slow bed, wide band"),
]


def both(geometry, froude, G, mu_w, cells, **kw):
    bed = ref.Bed(geometry=geometry, half_width=B, mu_w=mu_w, cells=cells)
    r_ref = ref.solve(bed, froude, G, **kw)
    r = granular.MovingBed(half_width=B, wall=mu_w, geometry=geometry, cells=cells).solve(
        froude=froude, pressure_gradient=G
    )
    return bed, r_ref, r


def test_same_problem_and_grid():
    # The reference states the thesis Table 5.1 values itself; the package's
    # material and defaults must be the same problem, else the comparison
    # compares different beds.
    m, bed = granular.materials.get("moving_bed"), ref.Bed()
    assert (m.d, m.rho_p, m.mu_0, m.b_mu, m.dilatancy_slope) == (bed.d, bed.rho_s, bed.mu_0, bed.b_mu, bed.dilatancy)
    assert m.phi_max == pytest.approx(bed.phi_max, rel=1e-15)
    assert scene.LOOSEST_SOLID_FRACTION == bed.phi_loosest and scene.DEFAULT_WALL_FRICTION == bed.mu_w
    mb = granular.MovingBed(half_width=B)
    assert (mb.gas.rho_g, mb.gas.eta_g, mb.gas.d, mb.g, mb.grading) == (bed.rho_g, bed.eta_g, bed.d, bed.g, bed.grading)
    for geometry in ("slot", "pipe"):
        _, r_ref, r = both(geometry, 0.5, 2000.0, 1.05, 200)
        np.testing.assert_allclose(r["x"], r_ref["x"], rtol=0, atol=4 * np.finfo(float).eps * B)  # tanh: an ulp


@pytest.mark.parametrize("cells", [200, 400])
@pytest.mark.parametrize("geometry,froude,G,mu_w,what", POINTS)
def test_agrees_with_the_independent_implementation(geometry, froude, G, mu_w, what, cells):
    bed, e, r = both(geometry, froude, G, mu_w, cells)
    d = r.diagnostics
    k = bed.rho_s * bed.g * bed.dilatancy / (bed.b_mu * e["p"])
    w0c = (bed.rho_s * bed.g * bed.phi_max - G) * (1.0 if geometry == "slot" else 0.5)
    tol = 0.5 * (k * B / (4 * cells)) ** 2 * w0c / (bed.rho_s * bed.g)
    umax = np.max(np.abs(e["u"]))

    def field(a, b):
        return np.max(np.abs(a - b)) / np.max(np.abs(b))

    diff = {
        "porosity": field(r["porosity"], e["eps"]),
        "solids velocity": field(r["solids_velocity"], e["u"]),
        "gas flux": field(r["gas_superficial_velocity"], e["q"]),
        "relative gas flux U": field(r["gas_relative_superficial_velocity"], e["U"]) if G > 0 else 0.0,
        "pressure": abs(d["pressure"] / e["p"] - 1),
        "slip (over max velocity)": abs(d["slip_velocity"] - e["slip"]) / umax,
        "bypass": abs(d["bypass_fraction"] - e["bypass"]) / max(e["bypass"], 1e-300)
        if e["bypass"] > 1e-12
        else abs(d["bypass_fraction"]),
        "gas flow rate": abs(d["gas_flow_rate"] / e["gas_flow"] - 1),
        "solids flow rate": abs(d["solids_flow_rate"] / e["solids_flow"] - 1),
    }
    bad = {name: v for name, v in diff.items() if not v <= tol}
    assert not bad, f"{what}: differences beyond 0.5 theta = {tol:.2e}: {bad}"
    assert d["gas_reverses_at_centre"] == e["gas_reverses_at_centre"]
    if what.startswith("wide"):
        assert e["band"] > 0.25 * B
    if what.startswith("rigid"):
        assert e["band"] == 0.0 and d["bypass_fraction"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("geometry,froude,G,mu_w,what", POINTS)
def test_reference_closed_form_is_its_ode(geometry, froude, G, mu_w, what):
    # The closed-form stress against solve_ivp on the stress equation itself,
    # on the same faces: the closed form is the equation's solution.
    bed = ref.Bed(geometry=geometry, half_width=B, mu_w=mu_w, cells=200)
    e, i = ref.solve(bed, froude, G), ref.solve(bed, froude, G, method="ivp", rtol=1e-12)
    for name in ("tau", "phi", "u", "q"):
        np.testing.assert_allclose(i[name], e[name], rtol=0, atol=1e-10 * np.max(np.abs(e[name])), err_msg=name)
    assert i["p"] == pytest.approx(e["p"], rel=1e-11)
    assert i["bypass"] == pytest.approx(e["bypass"], rel=1e-9, abs=1e-14)


def test_reference_balances():
    # Mass and momentum of the reference's own answer, by the trapezoidal
    # rule on the faces (O(h^2), hence the tolerances): the imposed mean
    # velocity and tau_w = weight less the gas, over the wall.
    for geometry in ("slot", "pipe"):
        bed = ref.Bed(geometry=geometry, half_width=B, cells=800)
        e = ref.solve(bed, 0.5, 2000.0)
        x, a = e["x"], (np.ones_like(e["x"]) if geometry == "slot" else e["x"])
        trap = lambda f: float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))  # noqa: E731
        w_mean = trap(e["phi"] * e["u"] * a) / trap(e["phi"] * a)
        assert w_mean == pytest.approx(0.5 * np.sqrt(bed.g * bed.d), rel=1e-5)
        wall = trap((bed.rho_s * e["phi"] * bed.g - 2000.0) * a) / a[-1]
        assert e["tau"][-1] == pytest.approx(wall, rel=1e-5)
        assert e["tau"][-1] == pytest.approx(bed.mu_w * e["p"], rel=1e-13)


@pytest.mark.parametrize("geometry", ["slot", "pipe"])
@pytest.mark.parametrize("froude,G,kind", [(0.05, 2800.0, "out_of_reach"), (0.5, 6000.0, "fluidised")])
def test_both_refuse_the_same_points(geometry, froude, G, kind):
    bed = ref.Bed(geometry=geometry, half_width=B, mu_w=1.1, cells=200)
    with pytest.raises(ref.NoSolution) as info:
        ref.solve(bed, froude, G)
    assert info.value.kind == kind
    with pytest.raises((granular.SolverError, ValueError)):
        granular.MovingBed(half_width=B, wall=1.1, geometry=geometry, cells=200).solve(
            froude=froude, pressure_gradient=G
        )


def test_wall_friction_beyond_the_closure_is_refused():
    # mu_w = 1.14 needs I = 0.07 at the wall, phi = 0.29 < 0.3: no state.
    bed = ref.Bed(half_width=B, mu_w=1.14, cells=200)
    with pytest.raises(ref.NoSolution, match="closure"):
        ref.solve(bed, 0.5, 0.0)
    with pytest.raises(granular.SolverError, match="loosen past phi_min"):
        granular.MovingBed(half_width=B, wall=1.14, cells=200).solve(froude=0.5, pressure_gradient=0.0)
