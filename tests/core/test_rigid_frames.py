"""Rigid transforms in coordinate frames: R_B = C R_A C^T and t_B = C t_A, against known answers and round trips.

The known answer is Unity's ROS-TCP-Connector (``Runtime/ROSGeometry/CoordinateSpaces.cs``), whose
``FLU.ConvertFromRUF`` maps a vector (x, y, z) to (z, -x, y) and a quaternion (x, y, z, w) to (z, -x, y, -w),
as ``tests/core/test_frames.py`` writes out; a pose is its rotation and its translation, each converted so.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import core
from core import rigid
from core_helpers import random_quaternions

PRESETS = list(core.PRESETS)
PAIRS = list(itertools.product(PRESETS, PRESETS))
S = float(np.sqrt(0.5))


def _poses(count: int, seed: int) -> np.ndarray:
    """``count`` hub transforms (w, x, y, z, tx, ty, tz): uniform rotations, translations of scale 3."""
    rng = np.random.default_rng(seed)
    return np.concatenate([random_quaternions(rng, count), rng.normal(scale=3.0, size=(count, 3))], axis=1)


def _angle(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The angle (rad) between the rotations of unit quaternions (w, x, y, z), accurate near zero."""
    return 4 * np.arctan2(
        np.minimum(np.linalg.norm(p - q, axis=1), np.linalg.norm(p + q, axis=1)),
        np.maximum(np.linalg.norm(p + q, axis=1), np.linalg.norm(p - q, axis=1)),
    )


def _matrices(hub: np.ndarray) -> np.ndarray:
    return rigid.encode_transforms(hub, 3, rigid.transform_spec("transform_matrix")).values["matrix"]


# Known answers


def test_a_unity_pose_is_the_ros_pose_of_ros_tcp_connector() -> None:
    # Unity: 90 degrees about up (+y), Quaternion (x, y, z, w) = (0, S, 0, S), and the translation (1, 2, 3).
    # ROS-TCP-Connector: the translation (z, -x, y) = (3, -1, 2), the quaternion (z, -x, y, -w) = (0, 0, S, -S).
    unity = np.array([[S, 0.0, S, 0.0, 1.0, 2.0, 3.0]])
    ros = rigid.change_frame_transforms(unity, 3, "RUF", "FLU")
    assert ros[0, 4:].tolist() == [3.0, -1.0, 2.0]
    theirs = np.array([[-S, 0.0, 0.0, S]])  # (0, 0, S, -S) as (w, x, y, z)
    np.testing.assert_array_equal(core.canonical(ros[:, :4]), core.canonical(theirs))


def test_random_unity_poses_convert_as_ros_tcp_connector_does() -> None:
    unity = _poses(1000, 1)
    x, y, z, w = core.components_from_quaternion(unity[:, :4], order="xyzw").T
    theirs_q = np.column_stack([-w, z, -x, y])  # (z, -x, y, -w) in (w, x, y, z) order
    tx, ty, tz = unity[:, 4:].T
    ros = rigid.change_frame_transforms(unity, 3, "RUF", "FLU")
    np.testing.assert_array_equal(core.canonical(ros[:, :4]), core.canonical(theirs_q))
    np.testing.assert_array_equal(ros[:, 4:], np.column_stack([tz, -tx, ty]))


# The change of frame: the formula, and round trips


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(PAIRS), st.integers(0, 2**32 - 1))
def test_applying_then_changing_frame_is_changing_frame_then_applying(pair: tuple[str, str], seed: int) -> None:
    a, b = (core.PRESETS[name].axes for name in pair)
    fa, fb = core.frame_of(a), core.frame_of(b)
    hub = _poses(20, seed)
    p = np.random.default_rng(seed + 1).normal(scale=5.0, size=(20, 3))
    moved, turned = rigid.apply_transforms(hub, 3, p, p)
    there = rigid.change_frame_transforms(hub, 3, a, b)
    moved_b, turned_b = rigid.apply_transforms(
        there, 3, core.vectors_in_frame(p, fa, fb), core.vectors_in_frame(p, fa, fb)
    )
    assert moved is not None and turned is not None and moved_b is not None and turned_b is not None
    np.testing.assert_allclose(core.vectors_in_frame(moved, fa, fb), moved_b, rtol=0, atol=1e-12)
    np.testing.assert_allclose(core.vectors_in_frame(turned, fa, fb), turned_b, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("source", "target"), [("RUF", "FLU"), ("FLU", "NED"), ("RDF", "FRU"), ("ENU", "RUB")])
def test_a_4x4_matrix_changes_frame_as_diag_c_1_t_diag_c_1_transposed(source: str, target: str) -> None:
    hub = _poses(500, 2)
    c = np.eye(4)
    c[:3, :3] = core.change_of_basis(core.frame_of(source), core.frame_of(target))
    expected = c @ _matrices(hub) @ c.T
    np.testing.assert_allclose(
        _matrices(rigid.change_frame_transforms(hub, 3, source, target)), expected, rtol=0, atol=1e-15
    )


def _targets(preset: str) -> list[rigid.TransformSpec]:
    """Every 3D transform format in ``preset``'s storage conventions (a pose: its quaternion and Euler angles)."""
    rotations = ["quaternion", "matrix", *(["euler"] if "sequence" in core.PRESETS[preset].conventions else [])]
    specs = [rigid.transform_spec(name, {"preset": preset}) for name in ("transform_matrix", "dual_quaternion")]
    specs.append(rigid.transform_spec("exp_coords", {"preset": preset}))
    specs += [rigid.transform_spec("pose", rotation=core.spec(r, {"preset": preset})) for r in rotations]
    return specs


def _stored(hub: np.ndarray, spec: rigid.TransformSpec) -> np.ndarray:
    """Hub transforms encoded in ``spec`` and decoded again, every convention as the reply states it."""
    encoded = rigid.encode_transforms(hub, 3, spec)
    values: dict[str, object] = dict(encoded.values)
    conventions = dict(encoded.conventions)
    rotation = None
    if encoded.rotation is not None:
        values["rotation"] = encoded.rotation.values
        rotation = core.spec(encoded.rotation.format, encoded.rotation.conventions)
    return rigid.decode_transforms(rigid.transform_spec(encoded.format, conventions, rotation=rotation), values).hub


@pytest.fixture(scope="module")
def thousand() -> np.ndarray:
    return _poses(1000, 3)


@pytest.mark.parametrize(("a", "b"), PAIRS, ids=lambda p: p)
def test_round_trips_over_every_pair_of_presets_stay_within_1e_12(a: str, b: str, thousand: np.ndarray) -> None:
    axes_a, axes_b = core.PRESETS[a].axes, core.PRESETS[b].axes
    for spec_a in _targets(a):
        start = _stored(thousand, spec_a)
        there = rigid.change_frame_transforms(start, 3, axes_a, axes_b)
        for spec_b in _targets(b):
            back = rigid.change_frame_transforms(_stored(there, spec_b), 3, axes_b, axes_a)
            angle = float(_angle(back[:, :4], start[:, :4]).max())
            shift = float(np.abs(back[:, 4:] - start[:, 4:]).max())
            assert angle <= 1e-12 and shift <= 1e-12, (spec_a, spec_b, angle, shift)


def test_the_change_of_frame_is_exact(thousand: np.ndarray) -> None:
    for a, b in PAIRS:
        axes_a, axes_b = core.PRESETS[a].axes, core.PRESETS[b].axes
        there = rigid.change_frame_transforms(thousand, 3, axes_a, axes_b)
        np.testing.assert_array_equal(rigid.change_frame_transforms(there, 3, axes_b, axes_a), thousand)


def test_no_change_without_two_frames_or_in_2d() -> None:
    hub = _poses(3, 4)
    assert rigid.change_frame_transforms(hub, 3, None, "FLU") is hub
    assert rigid.change_frame_transforms(hub, 3, "RUF", None) is hub
    assert rigid.change_frame_transforms(hub, 3, "NED", "FRD") is hub  # one basis, two names
    planar = np.array([[1.0, 0.0, 1.0, 2.0]])
    assert rigid.change_frame_transforms(planar, 2, "RUF", "FLU") is planar


# Frames and presets in the transform table


def test_a_preset_gives_its_axes_and_the_conventions_the_format_has() -> None:
    assert rigid.transform_spec("dual_quaternion", {"preset": "unity"}).conventions == {
        "order": "xyzw",
        "axes": "RUF",
        "preset": "unity",
    }
    assert rigid.transform_spec("dual_quaternion", {"preset": "unity", "order": "wxyz"})["order"] == "wxyz"
    matrix = rigid.transform_spec("transform_matrix", {"preset": "ned"})
    assert matrix.conventions == {"convention": "column_vectors", "axes": "NED", "preset": "ned"}
    assert rigid.transform_spec("exp_coords", {"axes": "rdf"}).axes == "RDF"
    assert rigid.transform_spec("exp_coords").conventions == {}  # no frame: none stated, none echoed
    pose = rigid.transform_spec("pose", rotation=core.spec("euler", {"preset": "unity"}))
    assert pose.axes == "RUF" and pose.rotation is not None and pose.rotation["sequence"] == "ZXY"


@pytest.mark.parametrize(
    ("fmt", "conventions", "field", "start"),
    [
        ("exp_coords", {"axes": "FBU"}, "axes", "Expected three letters naming different axes"),
        ("transform_matrix", {"axes": "XYZ"}, "axes", "Expected three letters naming different axes"),
        ("dual_quaternion", {"preset": "godot"}, "preset", "Expected `preset` to be one of"),
        ("pose", {"axes": "FLU"}, "axes", "Expected no `axes` for format 'pose'"),
        ("pose_2d", {"preset": "ros"}, "preset", "Expected no `preset` for format 'pose_2d'"),
        ("transform_matrix_2d", {"axes": "FLU"}, "axes", "Expected no `axes`"),
    ],
)
def test_bad_frames_are_refused_by_name(fmt: str, conventions: dict[str, str], field: str, start: str) -> None:
    with pytest.raises(core.ConventionError) as caught:
        rigid.transform_spec(fmt, conventions)
    assert caught.value.field == field
    assert caught.value.message.startswith(start), caught.value.message


def test_a_target_without_a_frame_takes_the_requests() -> None:
    assert rigid.spec_with_axes(rigid.transform_spec("exp_coords"), "RUF").conventions == {"axes": "RUF"}
    matrix = rigid.spec_with_axes(rigid.transform_spec("transform_matrix", {"preset": "ros"}), "RUF")
    assert matrix.axes == "FLU"  # a stated frame is kept
    pose = rigid.spec_with_axes(rigid.transform_spec("pose"), "NED")
    assert pose.rotation == core.spec("quaternion", {"axes": "NED"})
    planar = rigid.transform_spec("pose_2d")
    assert rigid.spec_with_axes(planar, "NED") is planar
