"""Random and hostile inputs through the constitutive laws (hypothesis,
bounded): NaN, +-inf, huge, tiny and negative numbers, strings, bools,
None, lists and arrays, as constructor parameters and as evaluation
inputs. Property: either a finite result, or a ValueError, TypeError or
granular.GranularError whose message names the parameter or input at
fault; never NaN or inf out, never another exception type. A last test
runs hostile evaluations in a child process, which must exit cleanly."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mpi4py import MPI

import granular
from granular import rheology as rh
from test_examples import clean_env

_serial = pytest.mark.skipif(MPI.COMM_WORLD.Get_size() > 1, reason="no MPI involved: fuzzed serially")
FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# -- hostile values ---------------------------------------------------------
SPECIAL = [
    0,
    -0.0,
    1e-320,
    5e-324,
    1e-300,
    1e300,
    1e308,
    -1e308,
    float("inf"),
    -float("inf"),
    float("nan"),
    -1,
    10**400,
    True,
    False,
    None,
    "abc",
    "1.0",
    b"1",
    [],
    complex(1, 1),
    object(),
]
hostile_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(SPECIAL), st.integers(-(10**30), 10**30)
)
hostile_input = st.one_of(
    hostile_number,
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=5),
    st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=5).map(np.array),
    st.sampled_from(
        [
            np.array([[0.1, 1.0], [2.0, 5.0]]),
            np.array(["a", "b"]),
            np.array([True, False]),
            np.array([], dtype=float),
            [[1.0, 2.0], [3.0]],
        ]
    ),
)
ACCEPTED = (ValueError, TypeError, granular.GranularError)


def finite(out) -> bool:
    """A finite float, bool or array (of floats or bools), or a tuple of them."""
    if isinstance(out, tuple):
        return all(finite(o) for o in out)
    if isinstance(out, (bool, np.bool_)):
        return True
    if isinstance(out, float):
        return math.isfinite(out)
    if isinstance(out, np.ndarray):
        return out.dtype == bool or (out.dtype.kind == "f" and bool(np.isfinite(out).all()))
    if isinstance(out, list):  # well_posed_window: intervals, open ends at 0 and inf
        return all(isinstance(w, tuple) and len(w) == 2 and 0 <= w[0] < w[1] for w in out)
    return False


def outcome(call, names, builds: bool = False) -> str:
    """Run ``call``; assert the property; "ok" or the exception's type name.
    ``names``: the names one of which an error message must contain;
    ``builds``: the call makes an object (no value to check)."""
    try:
        out = call()
    except ACCEPTED as err:
        message = str(err)
        assert message, f"{type(err).__name__} without a message"
        assert any(n in message for n in names), f"{type(err).__name__}: {message!r} names none of {names}"
        return type(err).__name__
    except Exception as err:  # noqa: BLE001 - any other type is a failure
        raise AssertionError(f"{type(err).__name__} (not ValueError/TypeError/GranularError): {err}") from err
    assert builds or finite(out), f"not finite: {out!r}"
    return "ok"


def mixed(valid, hostile=hostile_number):
    """A valid value most of the time, a hostile one otherwise."""
    return st.one_of(valid, valid, hostile)


# -- the laws and their methods ----------------------------------------------
friction = st.floats(0.05, 2.0)
LAWS = {
    "MuI": (
        rh.MuI,
        {
            "mu_s": st.floats(0.1, 0.5),
            "mu_2": st.floats(0.6, 1.2),
            "I_0": st.floats(1e-3, 1.0),
            "mu_inf": st.sampled_from([0.0, 0.0, 0.05]),
        },
    ),
    "LinearMuI": (rh.LinearMuI, {"mu_0": friction, "b_mu": st.floats(0.1, 5.0)}),
    "PartiallyRegularizedMuI": (
        rh.PartiallyRegularizedMuI,
        {
            "mu_s": st.floats(0.2, 0.4),
            "mu_2": st.floats(0.6, 0.9),
            "I_0": st.floats(0.1, 0.5),
            "mu_inf": st.sampled_from([0.05, 0.0]),
            "alpha": st.floats(0.5, 3.0),
        },
    ),
    "ConstantWallFriction": (rh.ConstantWallFriction, {"mu_w": st.floats(0.0, 2.0)}),
    "SaturatingWallFriction": (
        rh.SaturatingWallFriction,
        {
            "mu_inf": st.floats(0.1, 3.0),
            "c": st.floats(1e-3, 2.0),
            "zeta": st.floats(0.5, 5.0),
            "c_2": st.sampled_from([None, 0.5]),
            "beta_t": st.sampled_from([None, 1.0]),
        },
    ),
    "GeneralizedWallLaw": (
        rh.GeneralizedWallLaw,
        {
            "mu_pw": st.floats(0.1, 1.0),
            "b1": st.floats(0.0, 1.0),
            "c_I": st.floats(0.0, 2.0),
            "b2": st.floats(0.0, 2.0),
            "c_g": st.floats(0.1, 2.0),
            "a": st.floats(0.5, 2.0),
            "m": st.floats(0.5, 2.0),
        },
    ),
    "ErgunLaw": (
        rh.ErgunLaw,
        {"eta_g": st.floats(1e-6, 1e-3), "rho_g": st.floats(0.0, 10.0), "d": st.floats(1e-5, 1e-2)},
    ),
    "Regularization": (
        rh.Regularization,
        {
            "gd_min": st.floats(0.0, 1.0),
            "eta_max": st.floats(1.0, 1e9),
            "cap_form": st.sampled_from(["hard", "smooth"]),
        },
    ),
    "LinearDilatancy": (
        rh.LinearDilatancy,
        {"phi_max": st.floats(0.6, 0.9), "phi_min": st.floats(0.3, 0.55), "slope": st.sampled_from([None, 0.5, 2.0])},
    ),
    "EyringTemperatureModel": (
        rh.EyringTemperatureModel,
        {
            "rho": st.floats(500.0, 3000.0),
            "d": st.floats(1e-4, 1e-2),
            "eta_0": st.floats(0.1, 10.0),
            "k_0": st.floats(0.1, 10.0),
            "theta_star": st.floats(0.1, 50.0),
            "mu": st.floats(0.0, 1.0),
        },
    ),
    "PowerLawTemperatureFunction": (
        rh.PowerLawTemperatureFunction,
        {"prefactor": st.floats(0.1, 10.0), "exponent": st.floats(0.1, 3.0), "T_ref": st.floats(1e-4, 1.0)},
    ),
    "BagnoldTemperatureFunction": (
        rh.BagnoldTemperatureFunction,
        {"T_ref": st.floats(1e-4, 1.0), "exponent": st.floats(0.1, 3.0)},
    ),
    "YieldStressModel": (
        rh.YieldStressModel,
        {
            "mu_y": st.floats(0.2, 0.4),
            "mu": st.floats(0.45, 0.8),
            "rho": st.floats(500.0, 3000.0),
            "d": st.floats(1e-4, 1e-2),
            "eta_0": st.floats(0.1, 10.0),
            "k_0": st.floats(0.1, 10.0),
        },
    ),
}
# Methods: (name, inputs); "law" stands for a built friction law in the
# composite laws below.
METHODS = {
    "MuI": [
        ("mu", ("I",)),
        ("dmu_dI", ("I",)),
        ("inertial_number", ("mu_star",)),
        ("ill_posedness_indicator", ("I",)),
        ("is_well_posed", ("I",)),
    ],
    "LinearMuI": [("mu", ("I",)), ("dmu_dI", ("I",)), ("inertial_number", ("mu_star",))],
    "PartiallyRegularizedMuI": [("mu", ("I",)), ("dmu_dI", ("I",)), ("inertial_number", ("mu_star",))],
    "ConstantWallFriction": [("friction", ("v", "I")), ("friction_derivatives", ("v", "I"))],
    "SaturatingWallFriction": [("friction", ("v", "I")), ("friction_derivatives", ("v", "I")), ("temperature", ("v",))],
    "GeneralizedWallLaw": [("friction", ("v", "I")), ("slip_velocity", ("x", "I"))],
    "ErgunLaw": [
        ("pressure_gradient", ("U", "eps")),
        ("superficial_velocity", ("G", "eps")),
        ("inertial_ratio", ("U", "eps")),
        ("reynolds", ("U",)),
        ("dimensionless_gradient", ("G",)),
    ],
    "Regularization": [],
    "LinearDilatancy": [("solid_fraction", ("I",)), ("inertial_number", ("phi",)), ("dphi_dI", ("I",))],
    "EyringTemperatureModel": [
        ("viscosity", ("theta",)),
        ("temperature", ("eta",)),
        ("energy_source", ("shear_rate", "p", "theta")),
    ],
    "PowerLawTemperatureFunction": [("__call__", ("T",)), ("derivative", ("T",))],
    "BagnoldTemperatureFunction": [("__call__", ("T",)), ("derivative", ("T",))],
    "YieldStressModel": [
        ("shear_stress", ("p", "shear_rate", "T")),
        ("viscosity", ("p", "shear_rate", "T")),
        ("shear_rate", ("tau", "p", "T")),
        ("energy_source", ("p", "shear_rate", "T")),
    ],
}
# Names the native messages use for the Python inputs.
ALIASES = {
    "v": ("slip_velocity", "v ="),
    "G": ("pressure_gradient",),
    "mu_star": ("mu_star",),
    "x": ("x",),
    "eps": ("eps",),
}
# Valid evaluation inputs, so that most calls reach the native law.
INPUT = {
    "I": st.floats(0.0, 10.0),
    "mu_star": st.floats(0.0, 0.9),
    "v": st.floats(0.0, 10.0),
    "x": st.floats(0.0, 0.99),
    "U": st.floats(-1.0, 1.0),
    "G": st.floats(-1e4, 1e4),
    "eps": st.floats(0.3, 0.9),
    "phi": st.floats(0.3, 0.9),
    "theta": st.floats(1e-3, 100.0),
    "eta": st.floats(1.0, 1e5),
    "shear_rate": st.floats(0.0, 100.0),
    "p": st.floats(0.0, 1e4),
    "T": st.floats(1e-4, 10.0),
    "tau": st.floats(0.0, 1e4),
}


def names_of(inputs):
    return tuple(inputs) + tuple(a for n in inputs for a in ALIASES.get(n, ())) + ("inputs",)


@_serial
@pytest.mark.parametrize("law", sorted(LAWS))
def test_fuzz_law(law):
    cls, params = LAWS[law]

    @FUZZ
    @given(st.data())
    def run(data):
        kwargs = data.draw(st.fixed_dictionaries({k: mixed(v) for k, v in params.items()}), label="parameters")
        built = {}
        # The parameters named when the constructor refuses (a relation
        # such as mu_2 > mu_s names either).
        verdict = outcome(
            lambda: built.setdefault("law", cls(**kwargs)), tuple(kwargs) + ("mu_s", "phi_max"), builds=True
        )
        if verdict != "ok":
            assert "law" not in built
            return
        obj = built["law"]
        for method, inputs in METHODS[law]:
            values = data.draw(st.fixed_dictionaries({n: mixed(INPUT[n], hostile_input) for n in inputs}), label=method)
            fn = getattr(obj, method)
            outcome(lambda: fn(*values.values()), names_of(inputs))

    run()


@_serial
@FUZZ
@given(st.data())
def test_fuzz_composite_laws(data):
    """InertialRheology and PhiClosure over a friction law, with hostile
    grain parameters and inputs."""
    law = rh.MuI(0.38, 0.64, 0.279)
    d, rho_p = data.draw(mixed(st.floats(1e-5, 1e-2))), data.draw(mixed(st.floats(100.0, 1e4)))
    reg = data.draw(st.sampled_from([None, rh.Regularization(gd_min=1e-3), "yes", 1.0]))
    built = {}
    if (
        outcome(
            lambda: built.setdefault("r", rh.InertialRheology(law, d, rho_p, reg)),
            ("d", "rho_p", "regularization"),
            builds=True,
        )
        == "ok"
    ):
        r = built["r"]
        for method, inputs in (
            ("inertial_number", ("p", "shear_rate")),
            ("viscosity", ("p", "shear_rate")),
            ("shear_stress", ("p", "shear_rate")),
            ("shear_rate", ("tau", "p")),
        ):
            values = [data.draw(mixed(INPUT[n], hostile_input)) for n in inputs]
            outcome(lambda: getattr(r, method)(*values), names_of(inputs))
    phi_max, phi_min = data.draw(mixed(st.floats(0.6, 0.9))), data.draw(mixed(st.floats(0.3, 0.55)))
    if (
        outcome(
            lambda: built.setdefault("c", rh.PhiClosure(law, phi_max, phi_min, d, rho_p)),
            ("phi_max", "phi_min", "d", "rho_p"),
            builds=True,
        )
        == "ok"
    ):
        c = built["c"]
        for method, inputs in (
            ("pressure", ("phi", "shear_rate")),
            ("viscosity", ("phi", "shear_rate")),
            ("G", ("phi",)),
            ("solid_fraction", ("p", "shear_rate")),
            ("solid_fraction_from_inertial_number", ("I",)),
        ):
            values = [data.draw(mixed(INPUT[n], hostile_input)) for n in inputs]
            outcome(lambda: getattr(c, method)(*values), names_of(inputs))


@_serial
@FUZZ
@given(st.data())
def test_fuzz_functions_and_windows(data):
    """The free functions and the well-posed window's search parameters."""
    rho_s, rho_g, eps, g = (
        data.draw(mixed(v))
        for v in (st.floats(500.0, 5000.0), st.floats(0.0, 10.0), st.floats(0.0, 0.9), st.floats(1.0, 20.0))
    )
    outcome(lambda: rh.fluidisation_gradient(rho_s, rho_g, eps, g), ("rho_s", "rho_g", "eps", "g"))
    re, sc = data.draw(mixed(st.floats(1e-3, 1e3))), data.draw(mixed(st.floats(0.1, 10.0)))
    outcome(lambda: rh.wen_fan_peclet(re, sc), ("reynolds", "schmidt"))
    lo, hi = data.draw(mixed(st.floats(1e-12, 1e-3))), data.draw(mixed(st.floats(1.0, 1e4)))
    samples = data.draw(mixed(st.integers(2, 2000), st.one_of(hostile_number, st.just(2.5))))
    outcome(lambda: rh.MuI(0.38, 0.64, 0.279).well_posed_window(lo, hi, samples), ("I_lo", "I_hi", "samples"))


@_serial
@FUZZ
@given(st.data())
def test_fuzz_material_replace(data):
    """Material.replace with hostile values, and the laws of what it
    accepts: a Material whose laws build or refuse by name, or a refusal
    naming the field."""
    fields = ("d", "rho_p", "mu_s", "mu_2", "I_0", "phi_max", "phi_min", "dilatancy_slope", "mu_0", "b_mu")
    changes = data.draw(st.dictionaries(st.sampled_from(fields), mixed(st.floats(0.05, 0.9)), max_size=3))
    built = {}
    if (
        outcome(
            lambda: built.setdefault("m", granular.materials.get("glass_beads").replace(**changes)),
            tuple(changes),
            builds=True,
        )
        != "ok"
    ):
        return
    m = built["m"]
    for make in (m.mu_i, m.dilatancy, m.phi_closure, m.inertial_rheology):
        outcome(make, fields, builds=True)


# -- native loops in a child process ----------------------------------------
@_serial
def test_hostile_evaluations_in_a_child_process():
    """Native loops fed hostile arrays (empty, huge, subnormal, mixed with
    inf) in a fresh interpreter: it finishes cleanly whatever each call
    raises, so no input crashes the process."""
    code = textwrap.dedent("""
        import itertools, math
        import numpy as np
        import granular
        from granular import rheology as rh
        laws = [rh.MuI(0.38, 0.64, 0.279), rh.MuI(0.38, 0.64, 0.279, 0.05), rh.LinearMuI(1.0, 2.0),
                rh.PartiallyRegularizedMuI(0.38, 0.64, 0.279)]
        arrays = [np.array([]), np.full(100_000, 1e308), np.array([5e-324, 1e-320, math.inf]),
                  np.linspace(0, 1e300, 7).reshape(7, 1), np.zeros((0, 3))]
        calls = 0
        for law, a in itertools.product(laws, arrays):
            for method in ("mu", "dmu_dI", "inertial_number", "ill_posedness_indicator", "is_well_posed"):
                try:
                    getattr(law, method)(a)
                except (ValueError, TypeError, granular.GranularError):
                    pass
                calls += 1
        wall = rh.SaturatingWallFriction(3.0, 1.0, 0.5, 0.5, 1.0)
        for a in arrays:
            for call in (lambda: wall.friction(a, a), lambda: wall.friction_derivatives(a),
                         lambda: rh.ErgunLaw().superficial_velocity(a, 0.5),
                         lambda: rh.EyringTemperatureModel().viscosity(a)):
                try:
                    call()
                except (ValueError, TypeError, granular.GranularError):
                    pass
                calls += 1
        print("calls", calls)
    """)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env={**clean_env(), "OMP_NUM_THREADS": "1"}
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "calls 120" in out.stdout
