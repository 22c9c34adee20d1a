"""Random and hostile inputs through the cheap 1D scenes (hypothesis,
bounded): their constructors and small solves (a few dozen cells) with NaN,
+-inf, huge, tiny and negative numbers, strings, bools and None mixed in.
Property: either a Result whose fields and scalar diagnostics are finite
(bar the limits that are infinite by definition, such as the slip length
of a plug), or a ValueError, TypeError or granular.GranularError whose
message names the parameter at fault; never another exception type. The
edges of the valid ranges run in a child process, which must exit cleanly
(no native crash)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mpi4py import MPI

import granular
from granular import rheology as rh
from granular.errors import GranularWarning
from test_examples import clean_env

_serial = pytest.mark.skipif(MPI.COMM_WORLD.Get_size() > 1, reason="no MPI involved: fuzzed serially")
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

SPECIAL = [
    0,
    -0.0,
    1e-320,
    1e-300,
    1e300,
    1e308,
    -1e308,
    float("inf"),
    -float("inf"),
    float("nan"),
    -1,
    2.5,
    10**400,
    True,
    False,
    None,
    "abc",
    "10",
    [],
    (1, 2),
    object(),
]
hostile = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(SPECIAL), st.integers(-(10**12), 10**12)
)
ACCEPTED = (ValueError, TypeError, granular.GranularError)
#: Diagnostics that are infinite by definition in some states (a plug
#: sliding without shear has an infinite slip length, and so on).
MAY_BE_INFINITE = {"slip_length", "decay_length", "residence_time_ratio", "fluidisation_margin"}
#: Names an error may give for the material's values.
MATERIAL_NAMES = (
    "material",
    "d",
    "rho_p",
    "mu_s",
    "mu_2",
    "I_0",
    "phi_max",
    "phi_min",
    "mu_0",
    "b_mu",
    "dilatancy_slope",
    "temperature",
)


def mixed(valid, bad=hostile):
    """A valid value most of the time, a hostile one otherwise."""
    return st.one_of(valid, valid, valid, bad)


def parameters(data, valid, bad=None):
    """Keyword arguments: all valid about half of the time, otherwise with
    one or two of them replaced by a hostile value (``bad``: a key's own
    hostile values, beside the common ones)."""
    kw = data.draw(st.fixed_dictionaries(valid), label="valid parameters")
    n = data.draw(st.sampled_from([0, 0, 0, 1, 1, 2]))
    for key in data.draw(st.lists(st.sampled_from(sorted(valid)), min_size=n, max_size=n, unique=True)):
        kw[key] = data.draw(st.one_of(hostile, *(bad or {}).get(key, ())), label=f"hostile {key}")
    return kw


def check(build, solve, names):
    """Build the scene and solve it; assert the property (see the module
    docstring). ``names``: the names one of which an error must give."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GranularWarning)  # calibration and tension warnings are expected
        warnings.simplefilter("error", RuntimeWarning)  # NumPy overflow or 0/0 on the way is a failure
        try:
            result = solve(build())
        except ACCEPTED as err:
            message = str(err)
            assert message, f"{type(err).__name__} without a message"
            if not isinstance(err, granular.GranularError):  # a solver failure says what failed, in its terms
                assert any(n in message for n in names), f"{type(err).__name__}: {message!r} names none of {names}"
            return type(err).__name__
        except Exception as err:  # noqa: BLE001 - any other type is a failure
            raise AssertionError(f"{type(err).__name__} (not ValueError/TypeError/GranularError): {err}") from err
    assert isinstance(result, granular.Result)
    for name in result.fields:
        assert np.isfinite(result[name]).all(), name
    for key, value in result.diagnostics.items():
        if isinstance(value, float) and key not in MAY_BE_INFINITE:
            assert math.isfinite(value), f"diagnostic {key} = {value}"
    json.dumps(result.meta, allow_nan=False)
    return "ok"


def solve_keys(draw, keys, valid):
    """Exactly one of ``keys`` most of the time (two or none otherwise)."""
    chosen = draw(
        st.one_of(
            st.sampled_from([[k] for k in keys]),
            st.sampled_from([[k] for k in keys]),
            st.sampled_from([[], list(keys[:2])]),
        )
    )
    return {k: draw(mixed(valid[k])) for k in chosen}


GLASS = granular.materials.get("glass_beads")
MATERIALS = st.sampled_from(["glass_beads", GLASS, GLASS.replace(d=1e-3)])
BAD_MATERIALS = [st.sampled_from(["sand", 3, None, GLASS.as_dict(), "iron_beads", "silo_hopper"])]


@_serial
@FUZZ
@given(st.data())
def test_fuzz_vertical_chute(data):
    kw = parameters(
        data,
        {
            "material": MATERIALS,
            "half_width": st.floats(0.002, 0.1),
            "geometry": st.sampled_from(["slot", "pipe"]),
            "model": st.sampled_from(["mu_i", "phi_closure"]),
            "wall": st.sampled_from(["coulomb", "no_slip", "navier", rh.SaturatingWallFriction(0.6, 0.01, 1.0)]),
            "wall_friction": st.floats(0.4, 0.6),
            "slip_length_factor": st.floats(0.0, 5.0),
            "solid_fraction": st.floats(0.5, 0.65),
            "g": st.floats(1.0, 20.0),
            "cells": st.integers(4, 60),
            "grading": st.floats(0.0, 3.0),
        },
        {
            "material": BAD_MATERIALS,
            "geometry": [st.sampled_from(["annulus", 1, None])],
            "model": [st.sampled_from(["bingham", 0])],
            "wall": [st.sampled_from(["slippery", "perfect_slip", 0.5, None])],
        },
    )
    given_ = solve_keys(
        data.draw,
        ("flow_rate", "plug_velocity", "pressure"),
        {"flow_rate": st.floats(50.0, 1e4), "plug_velocity": st.floats(0.1, 10.0), "pressure": st.floats(1.0, 1e5)},
    )
    check(
        lambda: granular.VerticalChute(**kw),
        lambda s: s.solve(**given_),
        tuple(kw) + tuple(given_) + MATERIAL_NAMES + ("flow_rate", "plug_velocity", "pressure"),
    )


@_serial
@FUZZ
@given(st.data())
def test_fuzz_inclined_chute(data):
    kw = parameters(
        data,
        {
            "material": MATERIALS,
            "depth": st.floats(0.005, 0.05),
            "angle": st.floats(18.0, 34.0),
            "z0": st.floats(0.0, 0.002),
            "model": st.sampled_from(["mu_i", "phi_closure"]),
            "base": st.sampled_from(["no_slip", "navier", rh.GeneralizedWallLaw(0.6)]),
            "slip_length_factor": st.floats(0.0, 5.0),
            "solid_fraction": st.floats(0.5, 0.65),
            "g": st.floats(1.0, 20.0),
            "cells": st.integers(4, 60),
            "grading": st.floats(0.0, 3.0),
        },
        {
            "material": BAD_MATERIALS,
            "model": [st.sampled_from(["yield", 1])],
            "base": [st.sampled_from(["coulomb", "rough", None])],
            "angle": [st.floats(0.0, 90.0)],
        },
    )
    check(lambda: granular.InclinedChute(**kw), lambda s: s.solve(), tuple(kw) + MATERIAL_NAMES + ("base",))


@_serial
@FUZZ
@given(st.data())
def test_fuzz_shear_cell(data):
    kw = parameters(
        data,
        {
            "material": st.sampled_from(["glass_beads", GLASS]),
            "height": st.floats(0.004, 0.05),
            "gap": st.floats(0.002, 0.02),
            "velocity": st.floats(0.01, 1.0),
            "pressure": st.floats(10.0, 5000.0),
            "sidewall": st.sampled_from([None, rh.SaturatingWallFriction(0.5, 0.01, 1.0)]),
            "lateral_ratio": st.floats(0.3, 2.0),
            "solid_fraction": st.floats(0.5, 0.65),
            "g": st.floats(1.0, 20.0),
            "cells": st.integers(4, 200),
        },
        {"sidewall": [st.sampled_from(["rough", 0.5])], "gap": [st.floats(1e-5, 0.002)]},
    )
    check(lambda: granular.ShearCellProfile(**kw), lambda s: s.solve(), tuple(kw) + MATERIAL_NAMES)


@_serial
@FUZZ
@given(st.data())
def test_fuzz_moving_bed(data):
    kw = parameters(
        data,
        {
            "half_width": st.floats(0.005, 0.05),
            "geometry": st.sampled_from(["slot", "pipe"]),
            "wall": st.sampled_from([None, 1.05, 1.2, rh.ConstantWallFriction(1.1)]),
            "law": st.just("linear"),
            "cells": st.integers(8, 60),
            "grading": st.floats(0.0, 3.0),
            "g": st.floats(1.0, 20.0),
        },
        {
            "geometry": [st.just("annulus")],
            "wall": [st.sampled_from([-1.0, "x"])],
            "law": [st.sampled_from(["jop", "cubic"])],
        },
    )
    solids = solve_keys(
        data.draw,
        ("froude", "solids_flow_rate"),
        {"froude": st.floats(0.05, 2.0), "solids_flow_rate": st.floats(1.0, 100.0)},
    )
    gas = solve_keys(
        data.draw,
        ("pressure_gradient", "gas_flow_rate"),
        {"pressure_gradient": st.floats(0.0, 4000.0), "gas_flow_rate": st.floats(1e-4, 0.05)},
    )
    check(
        lambda: granular.MovingBed(**kw),
        lambda s: s.solve(**solids, **gas),
        tuple(kw)
        + tuple(solids)
        + tuple(gas)
        + MATERIAL_NAMES
        + ("froude", "solids_flow_rate", "pressure_gradient", "gas_flow_rate"),
    )


# -- the edges of the valid ranges, in a child process ------------------------
EDGES = textwrap.dedent("""
    import json, math, warnings
    import granular
    warnings.simplefilter("ignore")
    base = granular.materials.get("glass_beads")
    cases = []
    for d in (1e-7, 10.0):
        m = base.replace(d=d, rho_p=1e5 if d > 1 else 0.1)
        for g in (1e-6, 1e5):
            for b in (2 * d, 5e8 * d):
                for mu_w in (1e-3, 0.6):
                    for geometry in ("slot", "pipe"):
                        for key, value in (("flow_rate", 1e-9), ("flow_rate", 1e9), ("plug_velocity", 1e-9),
                                           ("plug_velocity", 1e3)):
                            cases.append(("VerticalChute", dict(material=m, half_width=b, geometry=geometry,
                                          wall="coulomb", wall_friction=mu_w, g=g, cells=4), {key: value}))
                        cases.append(("VerticalChute", dict(material=m, half_width=b, geometry=geometry,
                                      wall="no_slip", g=g, cells=4), {"pressure": 1e12}))
            for depth, angle in ((4 * d, 21.0), (1e9 * d, 32.7)):
                cases.append(("InclinedChute", dict(material=m, depth=depth, z0=depth, angle=angle, g=g, cells=4), {}))
            cases.append(("ShearCellProfile", dict(material=m, height=4 * d, gap=d, velocity=1e3, pressure=1e-6,
                          g=g, cells=4), {}))
    outcomes = {}
    for scene, kw, solve in cases:
        try:
            r = getattr(granular, scene)(**kw).solve(**solve)
            bad = [k for k, v in r.diagnostics.items() if isinstance(v, float) and not math.isfinite(v)
                   and k not in ("slip_length", "decay_length")]
            outcome = "ok" if not bad else "NOT FINITE " + ",".join(bad)
        except (ValueError, TypeError, granular.GranularError) as err:
            outcome = type(err).__name__
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
    print(json.dumps({"cases": len(cases), "outcomes": outcomes}))
""")


@_serial
def test_edges_of_the_valid_ranges_in_a_child_process():
    """Grains of 0.1 um and of 10 m, gravity from 1e-6 to 1e5 m/s^2, channels
    of 4 and of 1e9 grains, the smallest and largest imposed rates: every
    case gives a finite Result or a refusal, and the process exits
    cleanly."""
    out = subprocess.run(
        [sys.executable, "-c", EDGES], capture_output=True, text=True, env={**clean_env(), "OMP_NUM_THREADS": "1"}
    )
    assert out.returncode == 0, out.stderr[-3000:]
    report = json.loads(out.stdout.strip().splitlines()[-1])
    outcomes = report["outcomes"]
    assert not [k for k in outcomes if k.startswith("NOT FINITE")], outcomes
    assert outcomes.get("ok", 0) > 0 and sum(outcomes.values()) == report["cases"], outcomes
