"""Rigid transforms: round trips through every format (hypothesis), canonical output, refusals, 2D, and the
dimension change; see test_rigid_scipy.py for the comparison with scipy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import core
from core import rigid
from core_helpers import ROUND_TRIP

MATRIX = rigid.transform_spec("transform_matrix")
MATRIX_2D = rigid.transform_spec("transform_matrix_2d")
_POSE_WITH_INF = {"rotation": {"quaternion": [1, 0, 0, 0]}, "translation": [0, np.inf, 0]}

_finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
_quaternions = arrays(np.float64, 4, elements=_finite).filter(lambda q: np.linalg.norm(q) > 0.1)
_translations = arrays(np.float64, 3, elements=st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False))


def _hub(q: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.concatenate([q / np.linalg.norm(q), t])[None, :]


def _matrices(hub: np.ndarray, spec: rigid.TransformSpec = MATRIX, dimension: int = 3) -> np.ndarray:
    return rigid.encode_transforms(hub, dimension, spec).values["matrix"]


def _specs_3d() -> list[rigid.TransformSpec]:
    euler = core.spec("euler", {"sequence": "XYZ", "frame": "extrinsic", "unit": "deg"})
    return [
        MATRIX,
        rigid.transform_spec("transform_matrix", {"convention": "row_vectors"}),
        rigid.transform_spec("dual_quaternion"),
        rigid.transform_spec("dual_quaternion", {"order": "xyzw"}),
        rigid.transform_spec("exp_coords"),
        rigid.transform_spec("pose"),
        rigid.transform_spec("pose", rotation=euler),
        rigid.transform_spec("pose", rotation=core.spec("matrix", {"convention": "row_vectors"})),
        rigid.transform_spec("pose", rotation=core.spec("mrp")),
    ]


def _values(encoded: rigid.EncodedTransforms) -> dict:
    values: dict = dict(encoded.values)
    if encoded.rotation is not None:
        values["rotation"] = encoded.rotation.values
    return values


@settings(max_examples=60, deadline=None)
@given(_quaternions, _translations)
def test_every_3d_format_round_trips(q: np.ndarray, t: np.ndarray) -> None:
    hub = _hub(q, t)
    expected = _matrices(hub)
    for spec in _specs_3d():
        encoded = rigid.encode_transforms(hub, 3, spec, single=True)
        decoded = rigid.decode_transforms(spec, _values(encoded))
        assert decoded.single
        scale = 1 + np.abs(t).max()
        assert np.abs(_matrices(decoded.hub) - expected).max() <= ROUND_TRIP * scale, spec


@settings(max_examples=60, deadline=None)
@given(st.floats(-np.pi, np.pi), arrays(np.float64, 2, elements=st.floats(-100.0, 100.0)))
def test_every_2d_format_round_trips_and_embeds_in_3d(angle: float, t: np.ndarray) -> None:
    hub = np.array([[np.cos(angle), np.sin(angle), *t]])
    expected = _matrices(hub, MATRIX_2D, 2)
    specs = [
        MATRIX_2D,
        rigid.transform_spec("transform_matrix_2d", {"convention": "row_vectors"}),
        rigid.transform_spec("pose_2d"),
        rigid.transform_spec("pose_2d", rotation=core.spec("angle_2d", {"unit": "deg"})),
        rigid.transform_spec("pose_2d", rotation=core.spec("spinor_2d")),
    ]
    for spec in specs:
        decoded = rigid.decode_transforms(spec, _values(rigid.encode_transforms(hub, 2, spec)))
        assert np.abs(_matrices(decoded.hub, MATRIX_2D, 2) - expected).max() <= ROUND_TRIP * (1 + np.abs(t).max())
    in_3d = rigid.encode_transforms(hub, 2, MATRIX).values["matrix"][0]
    assert np.abs(in_3d[[0, 1, 3]][:, [0, 1, 3]] - expected[0]).max() <= ROUND_TRIP * (1 + np.abs(t).max())
    assert np.abs(in_3d[2] - [0.0, 0.0, 1.0, 0.0]).max() <= 1e-15
    back = rigid.decode_transforms(MATRIX, {"matrix": in_3d})
    assert np.abs(_matrices(back.hub, MATRIX_2D, 3) - expected).max() <= ROUND_TRIP * (1 + np.abs(t).max())


def test_outputs_are_canonical() -> None:
    hub = np.array([[-0.5, 0.5, -0.5, 0.5, 1, 2, 3]])
    dq = rigid.encode_transforms(hub, 3, rigid.transform_spec("dual_quaternion")).values["dual_quaternion"][0]
    assert dq[0] > 0 and np.isclose(dq[:4] @ dq[:4], 1) and abs(dq[:4] @ dq[4:]) < 1e-15
    m = _matrices(hub)[0]
    assert m[3].tolist() == [0.0, 0.0, 0.0, 1.0]
    pose = rigid.encode_transforms(hub, 3, rigid.transform_spec("pose"))
    assert pose.rotation is not None and pose.rotation.values["quaternion"][0, 0] > 0
    assert pose.rotation.conventions == {"order": "wxyz"}
    xi = rigid.encode_transforms(-hub, 3, rigid.transform_spec("exp_coords")).values["exp_coords"][0]
    assert np.linalg.norm(xi[:3]) <= np.pi


def test_the_2d_composition_is_the_matrix_product() -> None:
    rng = np.random.default_rng(2)
    angles = rng.uniform(-np.pi, np.pi, (2, 50))
    a = np.column_stack([np.cos(angles[0]), np.sin(angles[0]), rng.normal(size=(50, 2))])
    b = np.column_stack([np.cos(angles[1]), np.sin(angles[1]), rng.normal(size=(50, 2))])
    composed = _matrices(rigid.compose_transforms([a, b], 2), MATRIX_2D, 2)
    expected = _matrices(b, MATRIX_2D, 2) @ _matrices(a, MATRIX_2D, 2)
    assert np.abs(composed - expected).max() <= 1e-14
    identity = _matrices(rigid.compose_transforms([a, rigid.inverse_transforms(a, 2)], 2), MATRIX_2D, 2)
    assert np.abs(identity - np.eye(3)).max() <= 1e-14
    points = rng.normal(size=(50, 2))
    moved, turned = rigid.apply_transforms(a, 2, points, points)
    m = _matrices(a, MATRIX_2D, 2)
    assert np.abs(moved - (np.einsum("nij,nj->ni", m[:, :2, :2], points) + m[:, :2, 2])).max() <= 1e-14
    assert np.abs(turned - np.einsum("nij,nj->ni", m[:, :2, :2], points)).max() <= 1e-14


# Refusals: each names its field and reads "Expected ..., got ..."


def _refused(spec: rigid.TransformSpec, values: dict, field: str, text: str, **options) -> core.RotationError:
    with pytest.raises(core.RotationError) as caught:
        rigid.decode_transforms(spec, values, **options)
    assert caught.value.field == field
    assert caught.value.message.startswith("Expected") and text in caught.value.message
    return caught.value


def test_a_reflection_is_refused_even_with_normalize() -> None:
    m = np.diag([1.0, 1.0, -1.0, 1.0])
    for normalize in (False, True):
        _refused(MATRIX, {"matrix": m}, "matrix", "a reflection", normalize=normalize)
    _refused(MATRIX_2D, {"matrix": np.diag([1.0, -1.0, 1.0])}, "matrix", "a reflection")


def test_a_bad_last_row_is_refused_naming_the_layout() -> None:
    m = np.eye(4)
    m[3, 0] = 0.5
    error = _refused(MATRIX, {"matrix": [np.eye(4), m]}, "matrix", "last row")
    assert error.index == 1 and "got [0.5, 0.0, 0.0, 1.0]" in error.message
    rows = rigid.transform_spec("transform_matrix", {"convention": "row_vectors"})
    _refused(rows, {"matrix": m.T}, "matrix", "last column", normalize=True)
    m2 = np.eye(3)
    m2[2, 2] = 2
    _refused(MATRIX_2D, {"matrix": m2}, "matrix", "last row")


def test_a_row_vector_matrix_has_its_translation_in_the_last_row() -> None:
    rows = rigid.transform_spec("transform_matrix", {"convention": "row_vectors"})
    m = np.eye(4)
    m[3, :3] = [1, 2, 3]
    decoded = rigid.decode_transforms(rows, {"matrix": m})
    assert decoded.hub[0].tolist() == [1, 0, 0, 0, 1, 2, 3]


def test_non_orthogonal_blocks_are_refused_or_projected_with_their_defect() -> None:
    m = np.eye(4)
    m[0, 0] = 1.01
    _refused(MATRIX, {"matrix": m}, "matrix", "orthogonal")
    decoded = rigid.decode_transforms(MATRIX, {"matrix": m}, normalize=True)
    assert decoded.defect is not None and decoded.defect[0] == pytest.approx(0.0201)
    assert np.abs(_matrices(decoded.hub)[0] - np.eye(4)).max() <= 1e-15


def test_non_unit_dual_quaternions_are_refused_or_projected() -> None:
    spec = rigid.transform_spec("dual_quaternion")
    _refused(spec, {"dual_quaternion": [2, 0, 0, 0, 0, 0, 0, 0]}, "dual_quaternion", "|real| = 2")
    _refused(spec, {"dual_quaternion": [1, 0, 0, 0, 0.1, 0, 0, 0]}, "dual_quaternion", "real . dual = 0.1")
    _refused(spec, {"dual_quaternion": [0, 0, 0, 0, 1, 0, 0, 0]}, "dual_quaternion", "non-zero real", normalize=True)
    decoded = rigid.decode_transforms(spec, {"dual_quaternion": [2, 0, 0, 0, 0.2, 1, 2, 3]}, normalize=True)
    assert decoded.defect is not None and decoded.defect[0] == pytest.approx(1.0)
    assert np.allclose(decoded.hub[0], [1, 0, 0, 0, 1, 2, 3])
    within = rigid.decode_transforms(spec, {"dual_quaternion": [1 + 1e-9, 0, 0, 0, 1e-9, 0.5, 0, 0]})
    assert np.allclose(within.hub[0], [1, 0, 0, 0, 1, 0, 0])


@pytest.mark.parametrize(
    ("spec", "values", "field"),
    [
        (MATRIX, {"matrix": np.full((4, 4), np.nan)}, "matrix"),
        (
            rigid.transform_spec("dual_quaternion"),
            {"dual_quaternion": [1, 0, 0, 0, np.inf, 0, 0, 0]},
            "dual_quaternion",
        ),
        (rigid.transform_spec("exp_coords"), {"exp_coords": [0, 0, 0, np.nan, 0, 0]}, "exp_coords"),
        (
            rigid.transform_spec("pose"),
            {"rotation": {"quaternion": [1, 0, 0, 0]}, "translation": [0, np.inf, 0]},
            "translation",
        ),
        (MATRIX_2D, {"matrix": [[1, 0, np.nan], [0, 1, 0], [0, 0, 1]]}, "matrix"),
    ],
)
def test_non_finite_numbers_are_refused(spec, values, field) -> None:
    with pytest.raises(core.NonFiniteError) as caught:
        rigid.decode_transforms(spec, values)
    assert caught.value.field == field


def test_huge_exp_coords_are_refused_not_overflowed() -> None:
    _refused(rigid.transform_spec("exp_coords"), {"exp_coords": [1e308, 1e308, 0, 1, 1, 1]}, "exp_coords", "overflow")


def test_a_pose_needs_as_many_rotations_as_translations() -> None:
    values = {"rotation": {"quaternion": [[1, 0, 0, 0]] * 2}, "translation": [0, 0, 0]}
    _refused(rigid.transform_spec("pose"), values, "translation", "2 rotations and one translation")
    _refused(rigid.transform_spec("pose"), {"translation": [0, 0, 0]}, "rotation", "the field `rotation`")


def test_conventions_are_checked_once() -> None:
    with pytest.raises(core.ConventionError, match="Expected `order` to be one of 'wxyz', 'xyzw', got 'wzyx'"):
        rigid.transform_spec("dual_quaternion", {"order": "wzyx"})
    with pytest.raises(core.ConventionError, match="Expected no `unit`"):
        rigid.transform_spec("exp_coords", {"unit": "deg"})
    with pytest.raises(core.DimensionError, match="Expected a 2D rotation in a 'pose_2d', got 'quaternion'"):
        rigid.transform_spec("pose_2d", rotation=core.spec("quaternion"))
    with pytest.raises(core.ConventionError, match="Expected no `rotation`"):
        rigid.transform_spec("exp_coords", rotation=core.spec("quaternion"))
    with pytest.raises(core.ConventionError, match="Expected `format` to be one of 'transform_matrix'"):
        rigid.transform_spec("quaternion")


def test_3d_to_2d_needs_a_turn_about_z_and_no_z_translation() -> None:
    tilted = np.array([[np.cos(0.1), np.sin(0.1), 0, 0, 0, 0, 0]])
    with pytest.raises(core.DimensionError) as caught:
        rigid.encode_transforms(tilted, 3, MATRIX_2D)
    assert caught.value.field == "rotation"
    lifted = np.array([[1.0, 0, 0, 0, 1, 2, 0.5]])
    with pytest.raises(core.DimensionError, match="got z = 0.5") as caught:
        rigid.encode_transforms(lifted, 3, MATRIX_2D)
    assert caught.value.field == "translation"


def test_compose_refuses_mismatched_batches() -> None:
    a = np.tile([1.0, 0, 0, 0, 0, 0, 0], (3, 1))
    with pytest.raises(core.ShapeError, match=r"got lengths \[3, 2\]"):
        rigid.compose_transforms([a, a[:2]], 3)
    with pytest.raises(core.ShapeError):
        rigid.compose_transforms([], 3)
