"""Batch solves of the vertical chute (VerticalChute.solve_many): the same
profiles and diagnostics as one solve per value, failed values recorded
with their typed error, the levels without a native batch case by case,
bad input refused."""

from __future__ import annotations

import numpy as np
import pytest

import granular


def _chute(**kw):
    return granular.VerticalChute("glass_beads", half_width=0.01, wall="coulomb", wall_friction=0.3, cells=60, **kw)


def test_batch_equals_single_solves():
    chute = _chute()
    values = np.array([2.0, 5.0, 20.0])
    batch = chute.solve_many(flow_rate=values)
    assert len(batch) == 3 and batch.shape == (3, 61) and not batch.failed
    for k, q in enumerate(values):
        r = chute.solve(flow_rate=q)
        for name in r.fields:
            assert np.array_equal(batch[name][k], r[name]), name
        for name, value in r.diagnostics.items():
            if name != "solve_time":
                assert batch[name][k] == value, name
    df = batch.to_dataframe()
    assert list(df.index) == list(values) and df.index.name == "imposed_flow_rate"
    assert np.allclose(df["flow_rate"], values, rtol=1e-8)


def test_values_that_cannot_be_solved_are_recorded():
    # A wall this rough shears a band that alone carries more than 20 kg/(m s).
    chute = granular.VerticalChute(half_width=0.02, wall="coulomb", wall_friction=0.53, cells=60)
    with pytest.raises(granular.NegativeSlipError) as single:
        chute.solve(flow_rate=20.0)
    batch = chute.solve_many(flow_rate=[20.0, 60.0])
    assert list(batch.values) == [60.0] and batch["u"].shape[0] == 1
    assert batch.failed == {20.0: f"NegativeSlipError: {single.value}"}


def test_phi_closure_and_plug_velocity_batches():
    chute = granular.VerticalChute(
        "glass_beads", half_width=0.01, wall="coulomb", wall_friction=0.3, cells=60, model="phi_closure"
    )
    batch = chute.solve_many(plug_velocity=[0.2, 0.5])
    for k, v in enumerate([0.2, 0.5]):
        r = chute.solve(plug_velocity=v)
        assert np.array_equal(batch["phi"][k], r["phi"]) and batch["flow_rate"][k] == r.diagnostics["flow_rate"]


def test_levels_without_a_native_batch_solve_case_by_case():
    chute = granular.VerticalChute(
        "silo_hopper", half_width=0.02, model="granular_temperature", wall="no_slip", cells=40
    )
    batch = chute.solve_many(pressure=[2000.0, 3000.0])
    r = chute.solve(pressure=3000.0)
    assert np.array_equal(batch["u"][1], r["u"]) and batch["flow_rate"][1] == r.diagnostics["flow_rate"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({}, "exactly one of flow_rate, plug_velocity, pressure"),
        ({"flow_rate": [1.0], "pressure": [1.0]}, "exactly one"),
        ({"flow_rate": []}, "non-empty sequence"),
        ({"flow_rate": [[1.0, 2.0]]}, "non-empty sequence"),
        ({"flow_rate": [1.0, -2.0]}, "flow_rate"),
    ],
)
def test_bad_batches_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        _chute().solve_many(**kwargs)
