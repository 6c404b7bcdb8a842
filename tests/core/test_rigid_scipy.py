"""Rigid transforms against scipy's RigidTransform on 10,000 seeded random transforms: every conversion,
composition, inverse and application that scipy shares, to 1e-12."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import RigidTransform, Rotation

import core
from core import rigid
from core_helpers import AGAINST_SCIPY, random_quaternions

MATRIX = rigid.transform_spec("transform_matrix")
#: Random transforms per comparison (the issue asks for 10,000).
RANDOM_COUNT = 10_000


@pytest.fixture(scope="module")
def hub() -> np.ndarray:
    """10,000 seeded transforms: uniform rotations (not canonical), translations of a few units."""
    rng = np.random.default_rng(20251223)
    q = random_quaternions(rng, RANDOM_COUNT)
    return np.concatenate([q, rng.normal(scale=3.0, size=(RANDOM_COUNT, 3))], axis=1)


@pytest.fixture(scope="module")
def scipy_transforms(hub: np.ndarray) -> RigidTransform:
    return RigidTransform.from_components(hub[:, 4:], Rotation.from_quat(hub[:, :4], scalar_first=True))


def _matrices(hub: np.ndarray) -> np.ndarray:
    return rigid.encode_transforms(hub, 3, MATRIX).values["matrix"]


def _signed(dq: np.ndarray) -> np.ndarray:
    """Dual quaternions (N, 8), wxyz halves, with the canonical sign of the real part (w > 0 almost surely)."""
    return dq * np.where(dq[:, :1] < 0, -1.0, 1.0)


def test_matrix_to_and_from_scipy(hub, scipy_transforms) -> None:
    assert np.abs(_matrices(hub) - scipy_transforms.as_matrix()).max() <= AGAINST_SCIPY
    decoded = rigid.decode_transforms(MATRIX, {"matrix": scipy_transforms.as_matrix()})
    assert np.abs(_matrices(decoded.hub) - scipy_transforms.as_matrix()).max() <= AGAINST_SCIPY


def test_row_vector_matrices_are_the_transpose(hub, scipy_transforms) -> None:
    rows = rigid.encode_transforms(hub, 3, rigid.transform_spec("transform_matrix", {"convention": "row_vectors"}))
    assert np.abs(rows.values["matrix"] - scipy_transforms.as_matrix().transpose(0, 2, 1)).max() <= AGAINST_SCIPY


@pytest.mark.parametrize("order", ["wxyz", "xyzw"])
def test_dual_quaternions_to_and_from_scipy(hub, scipy_transforms, order) -> None:
    spec = rigid.transform_spec("dual_quaternion", {"order": order})
    ours = rigid.encode_transforms(hub, 3, spec).values["dual_quaternion"]
    theirs = scipy_transforms.as_dual_quat(scalar_first=order == "wxyz")
    w = ours[:, 0] if order == "wxyz" else ours[:, 3]
    assert (w >= 0).all()
    sign = np.where(theirs[:, :1] * ours[:, :1] < 0, -1.0, 1.0)
    assert np.abs(ours - sign * theirs).max() <= AGAINST_SCIPY
    decoded = rigid.decode_transforms(spec, {"dual_quaternion": theirs})
    assert np.abs(_matrices(decoded.hub) - scipy_transforms.as_matrix()).max() <= AGAINST_SCIPY


def test_exp_coords_to_and_from_scipy(hub, scipy_transforms) -> None:
    spec = rigid.transform_spec("exp_coords")
    ours = rigid.encode_transforms(hub, 3, spec).values["exp_coords"]
    assert np.abs(ours - scipy_transforms.as_exp_coords()).max() <= AGAINST_SCIPY
    decoded = rigid.decode_transforms(spec, {"exp_coords": scipy_transforms.as_exp_coords()})
    assert np.abs(_matrices(decoded.hub) - scipy_transforms.as_matrix()).max() <= AGAINST_SCIPY


def test_exp_coords_of_small_and_large_angles_match_scipy() -> None:
    """The series branch near the identity and the closed forms beyond it, and rotation vectors past pi."""
    rng = np.random.default_rng(3)
    axis = rng.normal(size=(2000, 3))
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    angle = np.concatenate([np.geomspace(1e-12, 0.2, 1000), np.linspace(0.2, 6.0, 1000)])
    coords = np.concatenate([axis * angle[:, None], rng.normal(size=(2000, 3))], axis=1)
    decoded = rigid.decode_transforms(rigid.transform_spec("exp_coords"), {"exp_coords": coords})
    assert np.abs(_matrices(decoded.hub) - RigidTransform.from_exp_coords(coords).as_matrix()).max() <= AGAINST_SCIPY
    back = rigid.encode_transforms(decoded.hub, 3, rigid.transform_spec("exp_coords")).values["exp_coords"]
    assert np.abs(back - RigidTransform.from_exp_coords(coords).as_exp_coords()).max() <= AGAINST_SCIPY


def test_pose_with_any_rotation_format_matches_scipy(hub, scipy_transforms) -> None:
    euler = core.spec("euler", {"sequence": "ZYX", "frame": "intrinsic", "unit": "rad"})
    spec = rigid.transform_spec("pose", rotation=euler)
    encoded = rigid.encode_transforms(hub, 3, spec)
    assert encoded.rotation is not None
    angles = encoded.rotation.values["angles"]
    translation, rotation = scipy_transforms.as_components()
    assert np.abs(encoded.values["translation"] - translation).max() <= AGAINST_SCIPY
    decoded = rigid.decode_transforms(spec, {"rotation": {"angles": angles}, "translation": translation})
    assert np.abs(_matrices(decoded.hub) - scipy_transforms.as_matrix()).max() <= AGAINST_SCIPY


def test_composition_matches_scipy(hub, scipy_transforms) -> None:
    """[a, b] applies a first: scipy's b * a."""
    order = np.random.default_rng(5).permutation(RANDOM_COUNT)
    composed = rigid.compose_transforms([hub, hub[order]], 3)
    assert np.abs(_matrices(composed) - (scipy_transforms[order] * scipy_transforms).as_matrix()).max() <= AGAINST_SCIPY
    one = rigid.compose_transforms([hub[:1], hub, hub[:1]], 3)
    expected = scipy_transforms[0] * scipy_transforms * scipy_transforms[0]
    assert np.abs(_matrices(one) - expected.as_matrix()).max() <= AGAINST_SCIPY


def test_inverse_matches_scipy(hub, scipy_transforms) -> None:
    inverse = rigid.inverse_transforms(hub, 3)
    assert np.abs(_matrices(inverse) - scipy_transforms.inv().as_matrix()).max() <= AGAINST_SCIPY


def test_application_matches_scipy(hub, scipy_transforms) -> None:
    rng = np.random.default_rng(9)
    points = rng.normal(scale=5.0, size=(RANDOM_COUNT, 3))
    moved, turned = rigid.apply_transforms(hub, 3, points, points)
    assert np.abs(moved - scipy_transforms.apply(points)).max() <= AGAINST_SCIPY
    assert np.abs(turned - scipy_transforms.rotation.apply(points)).max() <= AGAINST_SCIPY
    one, _ = rigid.apply_transforms(hub[:1], 3, points)
    assert np.abs(one - scipy_transforms[0].apply(points)).max() <= AGAINST_SCIPY


def test_mean_matches_scipy(hub, scipy_transforms) -> None:
    weights = np.random.default_rng(11).random(RANDOM_COUNT)
    for w in (None, weights):
        mean = rigid.mean_transforms(hub, 3, w)
        assert np.abs(_matrices(mean)[0] - scipy_transforms.mean(w).as_matrix()).max() <= AGAINST_SCIPY


def test_distance_is_the_angle_and_the_translation_length_of_a_inverse_b(hub, scipy_transforms) -> None:
    order = np.random.default_rng(13).permutation(RANDOM_COUNT)
    angle, length = rigid.distance_transforms(hub, hub[order], 3)
    relative = scipy_transforms.inv() * scipy_transforms[order]
    assert np.abs(angle - relative.rotation.magnitude()).max() <= AGAINST_SCIPY
    assert np.abs(length - np.linalg.norm(relative.translation, axis=1)).max() <= AGAINST_SCIPY
