"""Moving bed with countercurrent gas (MODELS 5): balances, Ergun at every
point, maldistribution against wall friction, fluidisation and controls."""

import numpy as np
import pytest

import granular

G = 9.81


def bed(wall=1.05, b=0.02, cells=200, **kw):
    return granular.MovingBed(half_width=b, wall=wall, cells=cells, **kw)


def trap(f, y):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(y)))


def test_balances_and_ergun_everywhere():
    b = bed()
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    d, y = r.diagnostics, r["x"]
    m = b.material
    # Solids: the mass-weighted mean velocity is the imposed Froude number,
    # and the imposed flow rate is rho_s int phi w_s dA (slot: 2 int_0^b).
    assert d["froude"] == pytest.approx(0.5, rel=1e-10)
    assert d["solids_flow_rate"] == pytest.approx(2 * m.rho_p * trap(r["phi"] * r["solids_velocity"], y), rel=1e-4)
    # Momentum: the wall carries the weight less the gas, p = tau_w / mu_w.
    tau_w = trap(m.rho_p * r["phi"] * G - 2000.0, y)
    assert float(r["tau"][-1]) == pytest.approx(tau_w, rel=1e-4)
    assert d["pressure"] == pytest.approx(float(r["tau"][-1]) / 1.05, rel=1e-10)
    # Gas: Ergun holds at every point with the local porosity, and the
    # superficial velocity relative to the solids is eps (w_g + w_s).
    eps, U = r["porosity"], r["gas_relative_superficial_velocity"]
    np.testing.assert_allclose(b.gas.pressure_gradient(U, eps), 2000.0, rtol=1e-12)
    np.testing.assert_allclose(U, eps * (r["gas_interstitial_velocity"] + r["solids_velocity"]), rtol=1e-12)
    # The normalised flux averages to 1; the bypass is half its mean deviation.
    w = r["normalised_gas_flux"]
    assert trap(w, y) / y[-1] == pytest.approx(1.0, rel=1e-12)
    assert d["bypass_fraction"] == pytest.approx(0.5 * trap(np.abs(w - 1), y) / y[-1], rel=1e-12)
    # The dilated wall band carries more gas: the gas passes the wall faster.
    assert eps[-1] > eps[0] and w[-1] > 1 > w[0] and d["residence_time_ratio"] < 1
    assert d["effective_gravity"] == pytest.approx(G - 2000.0 / (m.rho_p * trap(r["phi"], y) / y[-1]), rel=1e-12)


def test_maldistribution_grows_with_wall_friction():
    bypass = [
        bed(wall=mw).solve(froude=0.5, pressure_gradient=2000.0).diagnostics["bypass_fraction"]
        for mw in (0.9, 1.02, 1.05, 1.1)
    ]
    # Below mu_0 = 1 the bed slides as a plug: uniform porosity, no bypass.
    assert bypass[0] == pytest.approx(0.0, abs=1e-12)
    assert bypass[1] < bypass[2] < bypass[3]


def test_gas_flow_rate_control_round_trip():
    b = bed()
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    back = b.solve(froude=0.5, gas_flow_rate=r.diagnostics["gas_flow_rate"])
    assert back.diagnostics["pressure_gradient"] == pytest.approx(2000.0, rel=1e-8)


def test_reversal_and_fluidisation_are_reported():
    b = bed()
    # No gas pressure gradient: the descending solids drag the gas down.
    r = b.solve(froude=0.5, pressure_gradient=0.0)
    assert r.diagnostics["gas_reverses_at_centre"] and r.diagnostics["gas_flow_rate"] < 0
    # Above the weight of the loosest packing the trusted dilatancy admits
    # (rho_s 0.3 g = 2943 Pa/m) the bed still stands if its wall layer is
    # denser than what the gas carries ...
    r = b.solve(froude=0.5, pressure_gradient=3500.0)
    eps_w = r.diagnostics["porosity_wall"]
    assert r.diagnostics["fluidisation_margin"] == pytest.approx((1000 - 1) * (1 - eps_w) * G / 3500.0, rel=1e-9)
    assert r.diagnostics["fluidisation_margin"] > 1
    # ... and once the gas carries the dilated wall layer, it is refused,
    # never a profile.
    with pytest.raises(granular.SolverError, match="fluidis"):
        b.solve(froude=0.5, pressure_gradient=1000 * (1 - eps_w) * G * 1.02)


def test_bad_input():
    with pytest.raises(ValueError, match="froude"):
        bed().solve(froude=-1.0, pressure_gradient=1.0)
    with pytest.raises(ValueError, match="exactly one"):
        bed().solve(froude=0.5)
    with pytest.raises(ValueError, match="geometry"):
        granular.MovingBed(geometry="annulus")
    with pytest.raises(ValueError, match="wall"):
        granular.MovingBed(wall=-1.0)


def test_residence_time_distributions():
    from granular.scenes.moving_bed_rtd import fixed_bed_rtd, residence_time_distribution

    L = 1.0
    b = bed()
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    rtd = residence_time_distribution(r, L, points=20000)
    t, E = rtd["t"], rtd["E"]
    integral = float(np.sum(0.5 * (E[1:] + E[:-1]) * np.diff(t)))
    assert integral == pytest.approx(1.0, abs=1e-4)
    # The mean is the void volume over the gas flow (the streamtubes' L/w_g
    # weighted by their flux), computed independently from the fields.
    y, eps = r["x"], r["porosity"]
    void = 2 * trap(eps, y) * L
    assert rtd["void_time"] == pytest.approx(void / r.diagnostics["gas_flow_rate"], rel=1e-3)
    assert rtd["mean"] == pytest.approx(rtd["void_time"], rel=1e-3)
    # Fixed-bed limit: a plug (wall friction below mu_0, uniform porosity)
    # whose solids barely move has the fixed bed's RTD at the same gas flow.
    slow = bed(wall=0.9).solve(froude=1e-6, pressure_gradient=2000.0)
    moving = residence_time_distribution(slow, L, points=4000)
    fixed = fixed_bed_rtd(b, slow.diagnostics["gas_flow_rate"], L, moving["t"])
    np.testing.assert_allclose(moving["E"], fixed["E"], rtol=1e-4, atol=1e-6 * fixed["E"].max())
    # With the gas dragged down near the centre there is no RTD.
    with pytest.raises(ValueError, match="does not rise"):
        residence_time_distribution(b.solve(froude=0.5, pressure_gradient=0.0), L)


def test_pipe_balances():
    b = granular.MovingBed(geometry="pipe", half_width=0.02, wall=1.05, cells=200)
    r = b.solve(froude=0.5, pressure_gradient=2000.0)
    y, phi, u = r["x"], r["phi"], r["solids_velocity"]
    m = b.material
    assert r.diagnostics["froude"] == pytest.approx(0.5, rel=1e-10)
    # Mass: rho_s int phi w_s 2 pi r dr; momentum: R tau_w = int r (rho_s phi g - G) dr.
    assert r.diagnostics["solids_flow_rate"] == pytest.approx(2 * np.pi * m.rho_p * trap(phi * u * y, y), rel=1e-4)
    assert float(r["tau"][-1]) == pytest.approx(trap((m.rho_p * phi * G - 2000.0) * y, y) / y[-1], rel=1e-4)
    assert 0 < r.diagnostics["bypass_fraction"] < 1


# -- the printed wall law (thesis Table 5.1) -----------------------------------
D = 1e-3


def printed_wall(v):
    """mu_w = mu_w_inf (v'/(c_w + v'))^zeta with mu_w_inf 3, c_w 1, zeta 5, as printed."""
    return 3.0 * (v / (1.0 + v)) ** 5


def plug_froude(v, b_d, G_gas=0.0):
    """Fr_s of a plug (uniform phi_max) sliding at v' = v_slip / sqrt(p/rho_s)
    in a slot: the wall carries tau_w = (rho_s phi_max g - DP/L) b at
    p = tau_w / mu_w(v'), and a plug's mean velocity is its slip."""
    m = granular.materials.get("moving_bed")
    tau_w = (m.rho_p * m.phi_max * G - G_gas) * b_d * m.d
    return v * np.sqrt(tau_w / (m.rho_p * printed_wall(v))) / np.sqrt(G * m.d)


def reduced_slip(r):
    d = r.diagnostics
    return d["slip_velocity"] / np.sqrt(d["pressure"] / 1000.0)


@pytest.mark.parametrize("b_d", [20, 100])
def test_printed_wall_law_admits_no_slow_bed(b_d):
    from granular.rheology import SaturatingWallFriction

    b = bed(wall=SaturatingWallFriction(3.0, 1.0, 5.0), b=b_d * D)
    # With no friction at rest the slowest section is a plug (mu_w < mu_0 = 1,
    # nothing shears) at the v' minimising v' / sqrt(mu_w(v')): v' = 1.5.
    v = np.linspace(0.05, 10.0, 200_001)
    fr = plug_froude(v, b_d)
    v_slowest, fr_slowest = v[np.argmin(fr)], fr.min()
    assert v_slowest == pytest.approx(1.5, abs=1e-3) and printed_wall(v_slowest) < 1
    assert fr_slowest > 10  # far above Fr_s ~ 1
    for froude in (1.0, 0.98 * fr_slowest):
        with pytest.raises(granular.SolverError, match="out of reach"):
            b.solve(froude=froude, pressure_gradient=0.0)
    # Just above it the solver finds that plug: uniform porosity, no bypass,
    # sliding at the closed-form slip (the faster of the two plugs there).
    r = b.solve(froude=1.05 * fr_slowest, pressure_gradient=0.0)
    assert r.diagnostics["shear_band_width"] == 0 and r.diagnostics["bypass_fraction"] == pytest.approx(0, abs=1e-12)
    np.testing.assert_allclose(r["porosity"], 0.36, rtol=1e-12)
    assert reduced_slip(r) > v_slowest
    assert plug_froude(reduced_slip(r), b_d) == pytest.approx(1.05 * fr_slowest, rel=1e-6)
    # The wall shears the bed only once it reaches mu_0: (v'/(1 + v'))^5 = 1/3,
    # the plug's slip alone v'_0 sqrt(p/rho_s) then sets the onset.
    q = (1.0 / 3.0) ** 0.2
    v_0 = q / (1.0 - q)
    assert printed_wall(v_0) == pytest.approx(1.0, rel=1e-12)
    fr_0 = plug_froude(v_0, b_d)
    below = b.solve(froude=0.99 * fr_0, pressure_gradient=0.0)
    above = b.solve(froude=1.01 * fr_0, pressure_gradient=0.0)
    assert below.diagnostics["shear_band_width"] == 0 and reduced_slip(below) < v_0
    assert above.diagnostics["shear_band_width"] > 0 and reduced_slip(above) > v_0
    assert above.diagnostics["bypass_fraction"] > 0


def test_printed_wall_law_drags_the_gas_down():
    from granular.rheology import SaturatingWallFriction
    from granular.scenes.moving_bed import LOOSEST_SOLID_FRACTION

    # Even at the largest gradient the bed takes and the slowest solids the
    # printed law admits, the solids outrun the gas: the gas relative to them
    # (Ergun at the packed porosity, at most) is slower than their descent.
    b = bed(wall=SaturatingWallFriction(3.0, 1.0, 5.0), b=20 * D)
    G_gas = 0.99 * b.material.rho_p * LOOSEST_SOLID_FRACTION * G
    froude = 1.05 * plug_froude(np.linspace(0.05, 10.0, 200_001), 20, G_gas).min()
    relative = b.gas.superficial_velocity(G_gas, 0.36) / 0.36
    assert relative < froude * np.sqrt(G * D)
    r = b.solve(froude=froude, pressure_gradient=G_gas)
    assert np.all(r["gas_interstitial_velocity"] < 0) and r.diagnostics["gas_flow_rate"] < 0


# -- narrow channels -----------------------------------------------------------
def coulomb_band_over_width(mu_w, G_gas, m):
    """Band width over b of a Coulomb wall in the slot: in the band
    s = tau/p - mu_0 > 0 obeys p ds/dx = w_c - k s (the dilated band weighs
    less), w_c = rho_s phi_max g - DP/L, k = rho_s g a / b_mu, s = 0 at the
    band's edge x_y = b - delta and s = mu_w - mu_0 at the wall, with the
    core's p = w_c x_y / mu_0. To leading order in mu_w - mu_0 it is
    1 - mu_0/mu_w."""
    wc = m.rho_p * m.phi_max * G - G_gas
    k = m.rho_p * G * m.dilatancy_slope / m.b_mu
    lam = -(wc / (m.mu_0 * k)) * np.log(1.0 - k * (mu_w - m.mu_0) / wc)
    return lam / (1.0 + lam)


@pytest.mark.parametrize("mu_w", [1.02, 1.05, 1.10])
def test_coulomb_wall_band_scales_with_width(mu_w):
    m = granular.materials.get("moving_bed")
    frac = coulomb_band_over_width(mu_w, 2000.0, m)
    # Towards mu_w = mu_0 the closed form is b (1 - mu_0/mu_w); the lighter
    # band widens it beyond that.
    assert coulomb_band_over_width(1 + 1e-5, 2000.0, m) == pytest.approx(1 - 1 / (1 + 1e-5), rel=1e-3)
    assert frac > 1 - 1 / mu_w
    bands = []
    for b_d in (5, 20, 50):
        r = bed(wall=mu_w, b=b_d * D, cells=400).solve(froude=2.0, pressure_gradient=2000.0)
        y, I = r["x"], r["I"]
        k = int(np.argmax(I > 0))
        band = y[-1] - y[k]
        # The band's edge lies between the last face at rest and the first
        # that shears: within one (local) cell of the closed form.
        assert abs(band - frac * b_d * D) <= y[k] - y[k - 1]
        bands.append(band / (b_d * D))
        # The wall porosity: I_wall = (mu_w - mu_0)/b_mu whatever b.
        assert r.diagnostics["porosity_wall"] == pytest.approx(
            1 - m.phi_max + m.dilatancy_slope * (mu_w - 1) / 2, rel=1e-12
        )
    # Self-similar in x/b: the band is thinner than one grain for
    # b/d < 1/frac, and the model still dilates it as a continuum.
    assert max(bands) == pytest.approx(min(bands), rel=1e-9)


def test_coulomb_wall_bypass_barely_depends_on_width():
    bypass, relative = [], []
    for b_d in (5, 10, 20, 50):
        r = bed(wall=1.05, b=b_d * D, cells=400).solve(froude=0.5, pressure_gradient=2000.0)
        y, U = r["x"], r["gas_relative_superficial_velocity"]
        w = U / (trap(U, y) / y[-1])
        relative.append(0.5 * trap(np.abs(w - 1), y) / y[-1])
        bypass.append(r.diagnostics["bypass_fraction"])
    # Relative to the solids the gas flux is a function of x/b alone: its
    # maldistribution does not depend on b at all. In the lab frame the
    # solids' velocity contrast (growing as b^1.5) adds a few per cent.
    assert max(relative) == pytest.approx(min(relative), rel=1e-9)
    assert max(bypass) / min(bypass) - 1 < 0.03
    assert bypass[0] > 0.04


def test_rate_dependent_wall_maldistributes_narrow_channels_more():
    from granular.rheology import SaturatingWallFriction

    law = SaturatingWallFriction(1.3, 0.02, 1.0)
    runs = [bed(wall=law, b=b_d * D).solve(froude=0.5, pressure_gradient=2000.0) for b_d in (20, 50, 100, 200)]
    bypass = [r.diagnostics["bypass_fraction"] for r in runs]
    slip = [reduced_slip(r) for r in runs]
    friction = [float(r["tau"][-1]) / r.diagnostics["pressure"] for r in runs]
    # At a fixed Fr_s the wider channel has the larger p ~ b and so the
    # smaller v' ~ Fr_s sqrt(d/b): a weaker wall, a thinner band, less
    # bypass, down to a plug (mu_w < mu_0) at 200 d.
    assert np.all(np.diff(slip) < 0) and np.all(np.diff(bypass) < 0)
    np.testing.assert_allclose(friction, law.friction(np.array(slip)), rtol=1e-9)
    assert bypass[0] > 0.1 and friction[-1] < 1 and bypass[-1] == pytest.approx(0, abs=1e-12)


def test_constant_wall_law_is_a_coulomb_wall():
    from granular.rheology import ConstantWallFriction

    coulomb = bed(wall=1.05).solve(froude=0.5, pressure_gradient=2000.0)
    law = bed(wall=ConstantWallFriction(1.05)).solve(froude=0.5, pressure_gradient=2000.0)
    assert law.diagnostics["bypass_fraction"] == pytest.approx(coulomb.diagnostics["bypass_fraction"], rel=1e-6)


# -- bad operating points --------------------------------------------------------
@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(froude=-1.0, pressure_gradient=1000.0), "froude"),
        (dict(froude=float("nan"), pressure_gradient=1000.0), "froude"),
        (dict(solids_flow_rate=-1.0, pressure_gradient=1000.0), "solids_flow_rate"),
        (dict(solids_flow_rate=0.0, pressure_gradient=1000.0), "solids_flow_rate"),
        (dict(froude=0.5, gas_flow_rate=-1e-3), "gas_flow_rate"),
        (dict(froude=0.5, gas_flow_rate=0.0), "gas_flow_rate"),
        (dict(froude=0.5, pressure_gradient=-1.0), "pressure_gradient"),
        (dict(froude=0.5, pressure_gradient=float("inf")), "pressure_gradient"),
    ],
)
def test_bad_rates_name_their_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        bed().solve(**kw)


def test_above_fluidisation_is_refused():
    b = bed()
    m = b.material
    # Above the packed bed's weight nothing stands, whatever the porosity.
    weight = m.rho_p * m.phi_max * G
    with pytest.raises(granular.SolverError, match="fluidis"):
        b.solve(froude=0.5, pressure_gradient=1.01 * weight)
    # No section below that carries more gas than Ergun at the loosest
    # porosity the dilatancy reaches (0.7) at that weight, everywhere.
    most = b.gas.superficial_velocity(weight, 0.7) * 2 * b.half_width
    with pytest.raises(granular.SolverError, match="gas_flow_rate.*fluidis"):
        b.solve(froude=0.5, gas_flow_rate=1.01 * most)


@pytest.mark.parametrize(
    "phi_max, name", [(1.2, "phi_max"), (0.0, "phi_max"), (-0.1, "phi_max"), (float("nan"), "phi_max"), (1.0, "eps")]
)
def test_porosity_outside_the_unit_interval_is_refused(phi_max, name):
    # eps_min = 1 - phi_max outside (0, 1): a grain fraction above one, none,
    # or no pores for the gas. A solid fraction outside (0, 1] is refused by
    # the material itself, no pores by the bed.
    with pytest.raises(ValueError, match=name):
        material = granular.materials.get("moving_bed").replace(phi_max=phi_max)
        granular.MovingBed(material=material, half_width=0.02).solve(froude=0.5, pressure_gradient=1000.0)


def test_packing_looser_than_the_loosest_names_phi_max():
    # At or below the loosest packing the dilatancy is trusted to: refused,
    # naming the value the user gave.
    material = granular.materials.get("moving_bed").replace(phi_max=0.25)
    with pytest.raises(ValueError, match="phi_max = 0.25"):
        granular.MovingBed(material=material, half_width=0.02)
    # Just above it, a wall band that would have to loosen past it: no state,
    # saying why.
    material = granular.materials.get("moving_bed").replace(phi_max=0.35)
    with pytest.raises(granular.ClosureLimitError, match="loosen past phi_min"):
        granular.MovingBed(material=material, half_width=0.02).solve(froude=0.5, pressure_gradient=1000.0)


def test_below_the_slowest_flow_the_wall_admits():
    # A Coulomb wall above mu_0 shears a band that alone carries a flow:
    # slower beds are refused, saying so.
    with pytest.raises(granular.NegativeSlipError, match="negative slip velocity.*at least"):
        bed().solve(froude=0.01, pressure_gradient=1000.0)


def test_bypass_stays_a_fraction_where_the_gas_reverses():
    # Near the gas flow reversal the centre's gas flows down: the mean
    # deviation of w exceeds 1 there (1.11 at these conditions), the share
    # of the rising gas passing in excess of a uniform distribution not.
    r = granular.MovingBed().solve(froude=1.0, pressure_gradient=500.0)
    d, y, q = r.diagnostics, r["x"], r["gas_superficial_velocity"]
    assert d["gas_reverses_at_centre"] and q[0] < 0 < q[-1]
    w = r["normalised_gas_flux"]
    assert 0.5 * trap(np.abs(w - 1), y) / y[-1] > 1.0  # the old measure
    excess = trap(np.maximum(q - trap(q, y) / y[-1], 0.0), y)
    assert d["bypass_fraction"] == pytest.approx(excess / trap(np.maximum(q, 0.0), y), rel=1e-12)
    assert 0.0 < d["bypass_fraction"] < 1.0


def test_a_band_of_a_few_grains_is_flagged():
    # A channel 10 grains wide shears a band thinner than a grain.
    d = granular.MovingBed().material.d
    with pytest.warns(granular.errors.CalibrationWarning, match="narrower than 5 grain diameters"):
        r = granular.MovingBed(half_width=10 * d).solve(froude=0.5, pressure_gradient=2000.0)
    assert r.diagnostics["shear_band_width_d"] < 1.0 and not r.diagnostics["local_rheology_valid"]
    # A sliding plug has no band: nothing to flag.
    r = bed(wall=0.9).solve(froude=0.5, pressure_gradient=500.0)
    assert r.diagnostics["shear_band_width"] == 0.0 and r.diagnostics["local_rheology_valid"]


@pytest.mark.parametrize("pressure_gradient", [500.0, 1500.0, 2000.0, 2500.0])
def test_a_wall_smoother_than_the_bulk_slides_as_a_plug(pressure_gradient):
    # mu_w = 0.9 below mu_0 = 1: no shear anywhere, the bed slides at its
    # densest packing (was refused at some gradients: the dense plug's
    # round-off was taken for no state).
    r = granular.MovingBed(wall=0.9).solve(froude=1.0, pressure_gradient=pressure_gradient)
    d, m = r.diagnostics, granular.MovingBed().material
    assert d["shear_band_width"] == 0.0 and d["bypass_fraction"] == pytest.approx(0.0, abs=1e-12)
    assert np.all(r["phi"] == m.phi_max)
    # The plug's velocity is the mean: Fr_s sqrt(g d).
    assert d["slip_velocity"] == pytest.approx(1.0 * np.sqrt(9.81 * m.d), rel=1e-9)
