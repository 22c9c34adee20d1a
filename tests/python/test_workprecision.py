"""Work-precision study (granular.study.workprecision, `granular bench`):
the quick run writes its charts and numbers, errors fall with resolution,
and the observed orders agree with theory. The bands come from theory and
from the full run in benchmarks/results/workprecision.json (mu(I) chute
8.5 graded, 9.5 uniform, for Gauss-Legendre's 10; incline 1.51 and 1.50
for 1.5; temperature chute 2.00; stochastic wall 0.58 for 1/2)."""

import json
import math

import numpy as np
import pytest
from mpi4py import MPI

from granular.study import workprecision as wp

# Every rank measures the same serial 1D cases (the stochastic wall's runs on
# COMM_SELF) and rank 0 writes the files. Under mpirun, where that is what is
# checked, the shear cell's cases (two thirds of the quick run's time) are
# left to the serial run.
MEASURED = list(wp.CASES) if MPI.COMM_WORLD.Get_size() == 1 else [c for c in wp.CASES if not c.startswith("shear_cell")]


@pytest.fixture(scope="module")
def quick(shared_root):
    out = shared_root / "bench"
    return out, wp.run(out, quick=True, cases=MEASURED, progress=MPI.COMM_WORLD.rank == 0)


def lines(record, case):
    if case not in record["cases"]:
        pytest.skip(f"{case} is measured in the serial run")
    return record["cases"][case]["lines"]


def above_floor(errors):
    return [e for e in errors if e is not None and e > wp.FLOOR]


@pytest.mark.slow
def test_files_and_record(quick):
    out, record = quick
    on_disk = json.loads((out / "workprecision.json").read_text())
    assert list(on_disk["cases"]) == MEASURED == list(record["cases"])
    for name, case in on_disk["cases"].items():
        assert (out / case["png"]).stat().st_size > 10_000, name
        for line in case["lines"].values():
            n = len(line[case["resolution"]])
            assert n >= 3 and len(line["error"]) == n and len(line["time_s"]) == n
            assert all(t > 0 for t in line["time_s"])
    assert (out / "summary.png").stat().st_size > 10_000
    assert on_disk["machine"]["cores"] and on_disk["commit"] and on_disk["granular"]["version"]
    assert on_disk["quick"] is True


@pytest.mark.slow
def test_errors_decrease_with_resolution(quick):
    _, record = quick
    # Closed forms: every line, down to the round-off floor.
    for case in ("vertical_chute_mu_i", "inclined_chute_bagnold"):
        for label, line in lines(record, case).items():
            e = above_floor(line["error"])
            assert len(e) >= 3 and np.all(np.diff(e) < 0), (case, label, line["error"])
    # Richardson: the temperature chute at the scene's tolerance and tighter.
    for label, line in lines(record, "vertical_chute_temperature").items():
        if "1e-10" in label or "1e-12" in label:
            assert np.all(np.diff(line["error"]) < 0), (label, line["error"])
            assert line["newton_iterations"][0] > 0 and line["residual_evaluations"][0] > 0
    # Stochastic wall: longer runs, smaller statistical error.
    default = lines(record, "stochastic_wall")["64 grains, longer runs (default)"]
    assert default["error"][-1] < 0.25 * default["error"][0], default["error"]
    assert np.all(np.diff(default["force_intervals"]) > 0)
    # Shear cell, regime B: the bottom shear stress (RK4 shooting; serial run).
    if "shear_cell" in MEASURED:
        regime_b = next(v for k, v in lines(record, "shear_cell").items() if k.startswith("regime B"))
        assert np.all(np.diff(regime_b["bottom_shear_stress_error"]) < 0), regime_b["bottom_shear_stress_error"]


@pytest.mark.parametrize(
    "case, line, band",
    [
        ("vertical_chute_mu_i", "graded grid (2, default)", (7.5, 11.0)),  # 5-point Gauss-Legendre: 10
        ("vertical_chute_mu_i", "uniform grid", (7.5, 11.0)),
        ("inclined_chute_bagnold", "graded grid (1.5, default)", (1.4, 1.8)),  # sqrt singularity: 1.5
        ("inclined_chute_bagnold", "uniform grid", (1.45, 1.55)),
        ("vertical_chute_temperature", "Newton tol 1e-10 (default)", (1.9, 2.1)),  # finite volumes: 2
        ("inclined_chute_yield_stress", "graded grid (1.5, default)", (1.8, 2.3)),  # finite volumes: 2
        ("shear_cell_temperature", "graded grid (2.5, default)", (1.8, 2.2)),  # finite volumes: 2
        ("shear_cell_phi_closure", "regime A (500 Pa, sidewall friction)", (1.6, 2.4)),  # trapezoid sigma_zz: 2
        ("stochastic_wall", "64 grains, longer runs (default)", (0.3, 0.8)),  # Monte Carlo: 1/2
    ],
)
@pytest.mark.slow
def test_observed_orders(quick, case, line, band):
    _, record = quick
    order = lines(record, case)[line]["observed_order"]
    assert order is not None and band[0] <= order <= band[1], (case, line, order)


@pytest.mark.slow
def test_richardson_reference_is_recorded_and_checked(quick):
    _, record = quick
    ref = record["cases"]["vertical_chute_temperature"]["reference"]
    assert ref["kind"] == "Richardson"
    (entry,) = ref["per_line"].values()
    assert entry["extrapolated_u"] and entry["order_used_u"] == pytest.approx(2.0, abs=0.05)
    # The finer check run differs from the reference by its own predicted error.
    assert entry["check"]["ratio_to_predicted"] == pytest.approx(1.0, abs=0.1)
    assert record["cases"]["vertical_chute_temperature"]["scene_solve_check"]["max_difference_from_scene_solve"] == 0.0


def test_fit_and_extrapolation_on_known_data():
    n = np.array([10, 20, 40, 80, 160])
    fit = wp.fit_order(n, list(3.0 * n**-2.0))
    assert fit["observed_order"] == pytest.approx(2.0, rel=1e-12)
    # Below the floor nothing is fitted; a single point gives no order.
    assert wp.fit_order(n, [1e-3, 1e-6, 1e-15, 1e-16, 1e-16])["fit_range"] == [10.0, 20.0]
    assert wp.fit_order(n, [1e-3, 1e-15, 1e-16, 1e-16, 1e-16])["observed_order"] is None
    # Profiles u_n = u* + C h^3 on nested grids: the limit and the order come back.
    runs = []
    for cells in (8, 16, 32):
        y = np.linspace(0.0, 1.0, cells + 1)
        runs.append({"grid": y, "u": np.sin(y) + 0.1 * np.cos(3 * y) / cells**3, "scalar": 1.0 + 2.0 / cells**3})
    ref = wp.richardson(runs)
    assert ref["extrapolated_u"] and ref["order_u"] == pytest.approx(3.0, abs=1e-9)
    np.testing.assert_allclose(ref["u"], np.sin(runs[1]["grid"]), atol=1e-13)
    assert ref["scalar"] == pytest.approx(1.0, abs=1e-13)
    # No convergence (order outside the range): the finest run, not extrapolated.
    flat = [{"grid": r["grid"], "u": r["u"], "scalar": 1.0 + 1e-9 * (-1) ** i} for i, r in enumerate(runs)]
    assert not wp.richardson(flat)["extrapolated_scalar"]


def test_closed_forms_match_the_scenes_at_fine_resolution():
    import granular

    r = granular.VerticalChute(
        "glass_beads", half_width=wp.SLOT_B, wall="coulomb", wall_friction=wp.SLOT_MU_W, solid_fraction=wp.PHI, cells=64
    ).solve(flow_rate=wp.SLOT_Q)
    u, u_w = wp.slot_closed_form(r["y"])
    np.testing.assert_allclose(r["u"], u, rtol=1e-13)
    assert r.diagnostics["slip_velocity"] == pytest.approx(u_w, rel=1e-13)
    z = np.linspace(0.0, wp.INCLINE_H, 5)
    u, u_H = wp.bagnold(z)
    assert u[0] == 0.0 and u[-1] == u_H and math.isfinite(u_H) and np.all(np.diff(u) > 0)


def test_progress_bar_over_the_cases(tmp_path, monkeypatch, capsys):
    """One bar unit per case (granular._progress), one report line per case."""
    bars, updates = [], []

    def progress_bar(total, desc, **options):
        bars.append((total, options))
        bar = real(total, desc, **options)
        bar.update = lambda n=1: updates.append(n)  # a disabled bar counts nothing itself
        return bar

    real = wp.progress_bar
    monkeypatch.setattr(wp, "progress_bar", progress_bar)
    cases = ["vertical_chute_mu_i", "inclined_chute_bagnold"]
    wp.run(tmp_path, quick=True, cases=cases, progress=MPI.COMM_WORLD.rank == 0)
    ((total, options),) = bars
    assert total == len(cases) and sum(updates) == len(cases) and options["unit"] == "case"
    out = capsys.readouterr().out
    if MPI.COMM_WORLD.rank == 0:
        assert [line.split(":")[1].strip() for line in out.splitlines()] == cases
    wp.run(tmp_path, quick=True, cases=cases[:1], progress=False)
    assert capsys.readouterr().out == "" and bars[-1][1]["enabled"] is False


def test_unknown_case_is_refused(tmp_path):
    with pytest.raises(ValueError, match="not among"):
        wp.run(tmp_path, quick=True, cases=["silo"])
