"""The boundary data the 2D solver takes: named conditions (one meaning per
member, cpp/fv/flow2d.h BoundaryFace), built per side from named arrays,
with errors that name the field."""

import numpy as np
import pytest

from granular import _cpp
from granular.flow2d import FrictionWall, NavierSlip, StressFree, Traction, Velocity
from granular.flow2d.boundary import FIELDS, side_arrays

fv = _cpp.fv


def arrays(n, **over):
    a = {name: np.zeros((n, w) if w > 1 else n) for name, w in FIELDS.items()}
    a.update(over)
    return a


def test_side_from_named_arrays():
    kind = np.array([int(fv.BoundaryKind.velocity), int(fv.BoundaryKind.navier_slip), int(fv.BoundaryKind.friction)])
    side = fv.BoundarySide(
        kind=kind,
        **arrays(
            3,
            velocity=np.array([[1.0, -2.0], [0.5, 0.0], [0.0, 0.0]]),
            slip_length=np.array([0.0, 3e-3, 0.0]),
            wall_friction=np.array([0.0, 0.0, 0.4]),
        ),
    )
    assert len(side) == 3
    assert side[0].kind == fv.BoundaryKind.velocity and side[0].velocity == (1.0, -2.0)
    assert side[1].slip_length == 3e-3 and side[1].velocity == (0.5, 0.0)
    assert side[-1].wall_friction == 0.4 and side[-1].traction == (0.0, 0.0)
    with pytest.raises(IndexError):
        side[3]


def test_side_errors_name_the_field():
    with pytest.raises(ValueError, match="traction has 2 values, 4 needed"):
        fv.BoundarySide(kind=np.zeros(2, np.int32), **arrays(2, traction=np.zeros(2)))
    with pytest.raises(ValueError, match="boundary kind = 7"):
        fv.BoundarySide(kind=np.array([7]), **arrays(1))
    with pytest.raises(ValueError, match="theta_kind and theta go together"):
        fv.BoundarySide(kind=np.zeros(1, np.int32), **arrays(1), theta_kind=np.zeros(1, np.int32))


def test_one_face_condition():
    f = fv.BoundaryFace(fv.BoundaryKind.traction, traction=(0.0, -5.0))
    assert f.traction == (0.0, -5.0) and f.velocity == (0.0, 0.0)
    f.velocity = (1.0, 2.0)
    assert f.velocity == (1.0, 2.0)
    with pytest.raises(ValueError, match="pair"):
        f.velocity = (1.0,)


def test_conditions_fill_their_own_fields():
    """Each Python condition writes only the fields its kind reads; faces
    take the first condition whose where covers them."""
    mid = np.array([[0.1, 0.0], [0.3, 0.0], [0.6, 0.0], [0.9, 0.0]])
    normal = np.tile([0.0, -1.0], (4, 1))
    spec = [
        Velocity(0.0, -1.0, where=lambda x, y: x < 0.2),
        NavierSlip(2e-3, where=lambda x, y: x < 0.5),
        Traction(0.0, 3.0, where=lambda x, y: x < 0.7),
        FrictionWall(friction=0.35),
    ]
    kinds, fields, _ = side_arrays(spec, mid, normal, "south")
    assert list(kinds) == [Velocity.kind, NavierSlip.kind, Traction.kind, FrictionWall.kind]
    np.testing.assert_array_equal(fields["velocity"][:, 1], [-1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(fields["slip_length"], [0.0, 2e-3, 0.0, 0.0])
    np.testing.assert_array_equal(fields["traction"][:, 1], [0.0, 0.0, 3.0, 0.0])
    np.testing.assert_array_equal(fields["wall_friction"], [0.0, 0.0, 0.0, 0.35])
    kinds, fields, _ = side_arrays(StressFree(), mid, normal, "north")
    assert (fields["traction"] == 0).all() and (kinds == Traction.kind).all()
