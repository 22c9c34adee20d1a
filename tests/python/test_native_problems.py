"""The 1D solvers' native problems: classes with named fields and enum
kinds (granular._cpp.fv.*Problem), filled by name (granular._native), and
the solves that take them: the same answers as the scenes, and errors that
name what is wrong."""

from __future__ import annotations

import numpy as np
import pytest

import granular
from granular import _cpp, _native


def test_problem_by_name_and_its_errors():
    P = _cpp.fv.VerticalChuteProblem
    law = granular.VerticalChute("glass_beads", wall="no_slip").law
    pr = _native.problem(P, half_width=0.01, cells=50, law=law._cpp, wall=P.Wall.coulomb, mu_w=0.3)
    assert (pr.half_width, pr.cells, pr.wall, pr.mu_w) == (0.01, 50, P.Wall.coulomb, 0.3)
    assert pr.law is not None and pr.wall_law is None
    with pytest.raises(TypeError, match="VerticalChuteProblem has no field 'half_widht'"):
        _native.problem(P, half_widht=0.01)
    with pytest.raises(ValueError, match="geometry = 'tube' is not one of pipe, slot"):
        _native.kind(P.Geometry, "tube", "geometry")
    # Models bound by value are copied into the problem.
    T = _cpp.fv.TemperatureChuteProblem()
    assert T.model is None
    eyring = granular.VerticalChute("silo_hopper", model="granular_temperature", wall="no_slip").eyring
    T.model = eyring._cpp
    theta = np.array([0.5, 2.0])
    rho = np.full(2, 1500.0)
    assert np.array_equal(T.model.viscosity(theta, rho), eyring._cpp.viscosity(theta, rho))
    assert (T.newton.residual_tolerance, T.newton.max_iterations) == (1e-10, 200)


def test_native_vertical_chute_equals_the_scene():
    chute = granular.VerticalChute("glass_beads", half_width=0.01, wall="coulomb", wall_friction=0.3, cells=80)
    r = chute.solve(flow_rate=1.0)
    m, w = chute.material, chute.wall
    pr = _native.vertical_chute_problem(
        geometry="slot",
        model="mu_i",
        wall=w.kind,
        law=chute.law,
        half_width=0.01,
        d=m.d,
        rho_p=m.rho_p,
        phi=chute.solid_fraction,
        g=chute.g,
        mu_w=w.mu_w,
        cells=80,
        grading=chute.grading,
    )
    s = _cpp.fv.solve_vertical_chute(pr, _cpp.fv.ChuteConstraint.flow_rate, 1.0)
    assert np.array_equal(s["u"], r["u"])
    assert s["flow_rate"] == pytest.approx(1.0, rel=1e-8)
