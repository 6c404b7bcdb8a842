"""Every conversion path through ``core.decode`` / ``core.encode``, against scipy 1.17 ``Rotation``.

10,000 seeded random rotations plus the hard cases (identity, half turns about
each axis and random axes, turns within 1e-9 of the identity and of pi, axes
1e-9 apart, w = 0 quaternions). Angles are compared as rotations wherever a
format has more than one spelling of the same rotation.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import core
from core_helpers import (
    AGAINST_SCIPY,
    EULER_CONVENTIONS,
    ROUND_TRIP,
    matrix_angle_between,
    quaternion_angle_between,
    scipy_sequence,
    to_scipy,
)

UNITS = ("rad", "deg")


def scipy_values(r: Rotation, fmt: str, conv: dict) -> dict:
    """The values scipy gives for ``r`` in our format ``fmt`` (radians unless conv says deg)."""
    deg = conv.get("unit") == "deg"
    if fmt == "quaternion":
        q = r.as_quat(canonical=True, scalar_first=conv.get("order", "wxyz") == "wxyz")
        return {"quaternion": q}
    if fmt == "matrix":
        m = r.as_matrix()
        return {"matrix": m if conv.get("convention", "column_vectors") == "column_vectors" else m.transpose(0, 2, 1)}
    if fmt == "euler":
        return {
            "angles": r.as_euler(scipy_sequence(conv["sequence"], conv["frame"]), degrees=deg, suppress_warnings=True)
        }
    if fmt == "rotation_vector":
        return {"rotation_vector": r.as_rotvec(degrees=deg)}
    if fmt == "axis_angle":
        rotvec = r.as_rotvec()
        angle = np.linalg.norm(rotvec, axis=1)
        axis = np.where(angle[:, None] > 0, rotvec / np.where(angle > 0, angle, 1)[:, None], [1.0, 0.0, 0.0])
        return {"axis": axis, "angle": np.rad2deg(angle) if deg else angle}
    if fmt == "mrp":
        return {"mrp": r.as_mrp()}
    raise AssertionError(fmt)


def scipy_from_values(fmt: str, values: dict, conv: dict) -> Rotation:
    """scipy's reading of our format's values (an independent decoder)."""
    deg = conv.get("unit") == "deg"
    if fmt == "quaternion":
        return Rotation.from_quat(values["quaternion"], scalar_first=conv.get("order", "wxyz") == "wxyz")
    if fmt == "matrix":
        m = values["matrix"]
        return Rotation.from_matrix(
            m if conv.get("convention", "column_vectors") == "column_vectors" else np.swapaxes(m, -1, -2)
        )
    if fmt == "euler":
        return Rotation.from_euler(scipy_sequence(conv["sequence"], conv["frame"]), values["angles"], degrees=deg)
    if fmt == "rotation_vector":
        return Rotation.from_rotvec(values["rotation_vector"], degrees=deg)
    if fmt == "axis_angle":
        angle = np.deg2rad(values["angle"]) if deg else values["angle"]
        return Rotation.from_rotvec(values["axis"] * np.asarray(angle)[..., None])
    if fmt == "mrp":
        return Rotation.from_mrp(values["mrp"])
    raise AssertionError(fmt)


def format_cases():
    """(format, conventions) for every 3D format and every convention value."""
    cases = [("quaternion", {"order": order}) for order in core.QUATERNION_ORDERS]
    cases += [("matrix", {"convention": c}) for c in core.MATRIX_CONVENTIONS]
    cases += [
        ("euler", {"sequence": s, "frame": f, "unit": u}) for (s, f), u in itertools.product(EULER_CONVENTIONS, UNITS)
    ]
    cases += [("rotation_vector", {"unit": u}) for u in UNITS]
    cases += [("axis_angle", {"unit": u}) for u in UNITS]
    cases += [("mrp", {})]
    return cases


CASES = format_cases()
CASE_IDS = [f"{fmt}-{'-'.join(conv.values())}" if conv else fmt for fmt, conv in CASES]


def test_the_cases_cover_every_3d_format_and_convention():
    fmts = {fmt for fmt, _ in CASES}
    assert fmts == {name for name, f in core.FORMATS.items() if f.dimension == 3}
    assert sum(fmt == "euler" for fmt, _ in CASES) == 24 * 2  # 12 sequences x 2 frames x 2 units


@pytest.mark.parametrize(("fmt", "conv"), CASES, ids=CASE_IDS)
def test_encode_matches_scipy_as_rotations(fmt, conv, all_q):
    encoded = core.encode(all_q, 3, fmt, conv)
    assert encoded.format == fmt
    for name, value in conv.items():
        assert encoded.conventions[name] == (value.upper() if name == "sequence" else value)
    ours = scipy_from_values(fmt, encoded.values, conv)
    angle = quaternion_angle_between(ours.as_quat(scalar_first=True), all_q)
    assert angle.max() <= AGAINST_SCIPY, f"worst {angle.max():.3g} rad at {all_q[angle.argmax()]}"


@pytest.mark.parametrize(("fmt", "conv"), CASES, ids=CASE_IDS)
def test_decode_of_scipy_values_matches_scipy(fmt, conv, all_q):
    reference = to_scipy(all_q)
    values = scipy_values(reference, fmt, conv)
    decoded = core.decode(fmt, values, conv)
    assert decoded.dimension == 3 and not decoded.single
    assert decoded.hub.shape == (all_q.shape[0], 4)
    assert np.allclose(np.linalg.norm(decoded.hub, axis=1), 1, rtol=0, atol=1e-15)
    # scipy's reading of its own values (its Euler output is lossy near the lock)
    expected = scipy_from_values(fmt, values, conv).as_quat(scalar_first=True)
    angle = quaternion_angle_between(decoded.hub, expected)
    assert angle.max() <= AGAINST_SCIPY, f"worst {angle.max():.3g} rad at {all_q[angle.argmax()]}"


@pytest.mark.parametrize(("fmt", "conv"), CASES, ids=CASE_IDS)
def test_round_trip_format_hub_format(fmt, conv, all_q):
    """format -> quaternion -> format -> quaternion stays within 1e-12 rad."""
    encoded = core.encode(all_q, 3, fmt, conv)
    back = core.decode(fmt, encoded.values, conv).hub
    angle = quaternion_angle_between(back, all_q)
    assert angle.max() <= ROUND_TRIP, f"worst {angle.max():.3g} rad at {all_q[angle.argmax()]}"
    # the values come back too, except at a half turn, where v and -v (rotation
    # vector, mrp, quaternion) are the same rotation and rounding picks either,
    # and for Euler triples at the lock, compared as rotations above
    again = core.encode(back, 3, fmt, conv)
    keep = np.abs(all_q[:, 0]) > 1e-9
    for name, value in encoded.values.items():
        if fmt != "euler":
            np.testing.assert_allclose(
                again.values[name][keep], value[keep], rtol=0, atol=1e-12 if conv.get("unit") != "deg" else 1e-10
            )


def test_quaternion_output_equals_scipy_canonical_exactly(all_q):
    for order in core.QUATERNION_ORDERS:
        ours = core.encode(all_q, 3, "quaternion", {"order": order}).values["quaternion"]
        theirs = to_scipy(all_q).as_quat(canonical=True, scalar_first=order == "wxyz")
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=4.5e-16)


def test_matrix_output_equals_scipy(all_q):
    ours = core.encode(all_q, 3, "matrix").values["matrix"]
    theirs = to_scipy(all_q).as_matrix()
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-15)
    rows = core.encode(all_q, 3, "matrix", {"convention": "row_vectors"}).values["matrix"]
    np.testing.assert_array_equal(rows, ours.transpose(0, 2, 1))


def test_matrix_input_conventions_are_transposes(random_q):
    m = to_scipy(random_q).as_matrix()
    column = core.decode("matrix", {"matrix": m}).hub
    row = core.decode("matrix", {"matrix": m.transpose(0, 2, 1)}, {"convention": "row_vectors"}).hub
    assert quaternion_angle_between(column, row).max() <= 1e-15
    assert quaternion_angle_between(column, random_q).max() <= AGAINST_SCIPY


@pytest.mark.parametrize(("sequence", "frame"), EULER_CONVENTIONS)
def test_euler_angles_equal_scipy_away_from_lock_and_wrap(sequence, frame, random_q):
    ours = core.encode(random_q, 3, "euler", {"sequence": sequence, "frame": frame}).values["angles"]
    theirs = to_scipy(random_q).as_euler(scipy_sequence(sequence, frame))
    # scipy's range is closed at -pi; ours is (-pi, pi]: compare on the circle
    difference = np.angle(np.exp(1j * (ours - theirs)))
    np.testing.assert_allclose(difference, 0, atol=1e-12)
    np.testing.assert_allclose(ours[:, 1], theirs[:, 1], rtol=0, atol=1e-12)


def test_rotation_vector_and_mrp_values_equal_scipy(random_q):
    r = to_scipy(random_q)
    rotvec = core.encode(random_q, 3, "rotation_vector").values["rotation_vector"]
    np.testing.assert_allclose(rotvec, r.as_rotvec(), rtol=0, atol=1e-14)
    mrp = core.encode(random_q, 3, "mrp").values["mrp"]
    np.testing.assert_allclose(mrp, r.as_mrp(), rtol=0, atol=1e-15)


@pytest.mark.parametrize("fmt", ["euler", "rotation_vector", "axis_angle"])
def test_degrees_are_the_radians_scaled(fmt, random_q):
    conv = {"sequence": "ZXZ", "frame": "extrinsic"} if fmt == "euler" else {}
    rad = core.encode(random_q, 3, fmt, {**conv, "unit": "rad"}).values
    deg = core.encode(random_q, 3, fmt, {**conv, "unit": "deg"}).values
    for name in rad:
        scale = 1.0 if name == "axis" else 180 / np.pi
        np.testing.assert_allclose(deg[name], rad[name] * scale, rtol=1e-15, atol=1e-13)
    decoded = core.decode(fmt, deg, {**conv, "unit": "deg"}).hub
    assert quaternion_angle_between(decoded, random_q).max() <= ROUND_TRIP


def test_default_conventions_are_stated():
    q = np.array([1.0, 0.0, 0.0, 0.0])
    assert core.encode(q[None], 3, "quaternion").conventions == {"order": "wxyz"}
    assert core.encode(q[None], 3, "matrix").conventions == {"convention": "column_vectors"}
    assert core.encode(q[None], 3, "rotation_vector").conventions == {"unit": "rad"}
    assert core.encode(q[None], 3, "euler", {"sequence": "zyx", "frame": "intrinsic"}).conventions == {
        "sequence": "ZYX",
        "frame": "intrinsic",
        "unit": "rad",
    }


def test_single_rotation_keeps_its_shape():
    decoded = core.decode("quaternion", {"quaternion": [0.0, 0.0, 0.0, 2.0]}, normalize=True)
    assert decoded.single and decoded.hub.shape == (1, 4)
    encoded = core.encode(decoded.hub, 3, "matrix", single=True)
    assert encoded.values["matrix"].shape == (3, 3)
    np.testing.assert_allclose(encoded.values["matrix"], np.diag([-1.0, -1.0, 1.0]), atol=1e-16)
    euler = core.convert(
        "matrix", {"matrix": np.eye(3)}, "euler", to_conventions={"sequence": "xyz", "frame": "extrinsic"}
    )
    assert euler.values["angles"].shape == (3,)
    axis_angle = core.convert("quaternion", {"quaternion": [1.0, 0, 0, 0]}, "axis_angle")
    assert axis_angle.values["axis"].shape == (3,) and axis_angle.values["angle"].shape == ()


def test_batch_of_one_stays_a_batch():
    encoded = core.convert("quaternion", {"quaternion": [[1.0, 0, 0, 0]]}, "rotation_vector")
    assert encoded.values["rotation_vector"].shape == (1, 3)


def test_convert_between_every_pair_of_3d_formats(random_q):
    sample = random_q[:500]
    formats = [
        (fmt, conv)
        for fmt, conv in CASES
        if conv.get("unit", "rad") == "rad" and (fmt != "euler" or conv["sequence"] in ("zyx", "zxz"))
    ]
    for (source, source_conv), (target, target_conv) in itertools.product(formats, repeat=2):
        values = core.encode(sample, 3, source, source_conv).values
        converted = core.convert(source, values, target, conventions=source_conv, to_conventions=target_conv)
        back = scipy_from_values(target, converted.values, target_conv).as_quat(scalar_first=True)
        assert quaternion_angle_between(back, sample).max() <= ROUND_TRIP, (source, target)


def test_radians_that_look_like_degrees_are_flagged():
    decoded = core.decode(
        "euler", {"angles": [[10.0, 20.0, 30.0], [0.1, 0.2, 0.3]]}, {"sequence": "xyz", "frame": "intrinsic"}
    )
    assert decoded.radians_look_like_degrees.tolist() == [True, False]
    decoded = core.decode(
        "euler", {"angles": [[10.0, 20.0, 30.0]]}, {"sequence": "xyz", "frame": "intrinsic", "unit": "deg"}
    )
    assert decoded.radians_look_like_degrees is None
    decoded = core.decode("rotation_vector", {"rotation_vector": [[0, 0, 7.0], [0, 0, 6.0]]})
    assert decoded.radians_look_like_degrees.tolist() == [True, False]


def test_rotation_vectors_of_extreme_norm():
    # |r|^2 overflows above 1e154: the norm is rescaled, and only a norm beyond the float range is refused
    big = core.decode("rotation_vector", {"rotation_vector": [[1e200, 0, 0], [0, 0, 0.5]]})
    half = 1e200 / 2  # exact; numpy's trigonometry reduces such arguments exactly
    expected = np.array([[np.cos(half), np.sin(half), 0, 0], [np.cos(0.25), 0, 0, np.sin(0.25)]])
    assert core.equal(big.hub, expected, 3, atol=1e-9).all()
    assert big.radians_look_like_degrees.tolist() == [True, False]
    with pytest.raises(
        core.InvalidRotationError,
        match="^Expected a rotation vector whose norm .* fits a 64-bit float, got an overflow",
    ) as caught:
        core.decode("rotation_vector", {"rotation_vector": [[0, 0, 1.0], [1.5e308, 1.5e308, 0]]})
    assert caught.value.index == 1 and caught.value.field == "rotation_vector"


def test_defect_is_reported(random_q):
    scaled = random_q[:10] * 1.0000001
    decoded = core.decode("quaternion", {"quaternion": scaled})
    np.testing.assert_allclose(decoded.defect, 1e-7, rtol=1e-6)
    decoded = core.decode("matrix", {"matrix": to_scipy(random_q[:10]).as_matrix()})
    assert decoded.defect.shape == (10,) and decoded.defect.max() < 1e-14


def test_matrix_hard_cases_against_scipy(hard_q):
    ours = core.encode(hard_q, 3, "matrix").values["matrix"]
    assert matrix_angle_between(ours, to_scipy(hard_q).as_matrix()).max() <= 1e-15


@pytest.mark.parametrize(
    ("fmt", "conv"),
    [case for case in CASES if case[1].get("unit", "rad") == "rad"],
    ids=[i for i, case in zip(CASE_IDS, CASES, strict=True) if case[1].get("unit", "rad") == "rad"],
)
def test_few_rows_and_many_rows_take_the_same_values(fmt, conv, all_q):
    """Kernels use fewer numpy calls below 64 rows and blocks of rows above; both must agree."""
    sample = all_q[-300:]  # mostly the hard cases
    many = core.encode(sample, 3, fmt, conv).values
    few = [core.encode(sample[i : i + 7], 3, fmt, conv).values for i in range(0, len(sample), 7)]
    for name, value in many.items():
        np.testing.assert_allclose(np.concatenate([part[name] for part in few]), value, rtol=0, atol=2e-15)
    back_many = core.decode(fmt, many, conv).hub
    back_few = np.concatenate(
        [core.decode(fmt, {k: v[i : i + 7] for k, v in many.items()}, conv).hub for i in range(0, len(sample), 7)]
    )
    assert quaternion_angle_between(back_many, back_few).max() <= 2e-15


def test_few_matrices_within_tolerance_are_projected_exactly_too():
    r = Rotation.from_rotvec([[0.3, -1.2, 2.0], [3.0, 0.1, 0.0]])
    m = r.as_matrix() @ np.diag([1 + 2.5e-7, 1 - 2e-7, 1 + 1e-7])
    u, _, vt = np.linalg.svd(m)
    expected = Rotation.from_matrix(u @ vt).as_quat(scalar_first=True)
    decoded = core.decode("matrix", {"matrix": m})
    assert quaternion_angle_between(decoded.hub, expected).max() <= 1e-14
