"""The scalar path for one rotation (core._one) against the array path, which a batch of two takes.

Each case decodes (or encodes) one rotation alone, and the same rotation as the first row of a batch of two:
the results must agree to an ulp or two (1e-15, relative above 1; angles in degrees to 1e-15 rad), and exactly
where no transcendental function is involved. The one-rotation forms (a list, a nested list, an array of one row
or of the bare shape) must also agree with each other and report ``single`` as given.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import core
from core import _native, _one
from core._axis_angle import HALF_TURN_TOLERANCE
from core._euler import FRAMES, SEQUENCES

TOLERANCE = 1e-15
EULER = [(seq, frame) for seq in SEQUENCES for frame in FRAMES]
#: The 3D formats with a scalar path, with one set of conventions each beyond their defaults.
ONE_PATH = [
    ("quaternion", {"order": "wxyz"}),
    ("quaternion", {"order": "xyzw"}),
    ("axis_angle", {"unit": "rad"}),
    ("axis_angle", {"unit": "deg"}),
    ("rotation_vector", {"unit": "rad"}),
    ("rotation_vector", {"unit": "deg"}),
    ("mrp", {}),
    ("matrix", {"convention": "column_vectors"}),
    ("matrix", {"convention": "row_vectors"}),
    *[("euler", {"sequence": s, "frame": f, "unit": u}) for s, f in EULER for u in ("rad", "deg")],
    # Presets fill in order, sequence, frame, unit and Euler signs (Unreal's --+, which the scalar path declines):
    # one rotation must still agree with a batch under each, left-handed ones (unity, unreal) among them.
    *[
        (name, {"preset": preset})
        for preset, row in core.PRESETS.items()
        for name in ("quaternion", "axis_angle", "rotation_vector", "mrp", "matrix", "euler")
        if name != "euler" or "sequence" in row.conventions
    ],
    ("euler", {"sequence": "ZYZ", "frame": "intrinsic", "unit": "deg", "signs": "+-+"}),
]
IDS = [f"{name}-{'-'.join(conventions.values())}" for name, conventions in ONE_PATH]


def close(one: np.ndarray, batch: np.ndarray, per_radian: float = 1.0) -> None:
    """Within TOLERANCE, absolute (times ``per_radian`` for angles in another unit) or relative."""
    assert one.shape == batch.shape
    np.testing.assert_allclose(one, batch, rtol=TOLERANCE, atol=TOLERANCE * per_radian)


def random_quaternions(n: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


#: Quaternions where the encoders branch: identity, half turns (w = 0, and within the snap), signs of zero,
#: tiny turns, gimbal locks of ZYX and ZYZ, and w < 0.
EDGES = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, -1.0],
        [0.0, -0.0, 0.6, -0.8],
        [1e-17, 1e-17, -0.6, 0.8],
        [-1e-15, -1.0, 0.0, 0.0],
        [0.5, -0.5, 0.5, -0.5],
        [np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0],
        [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)],
        [1.0 - 1e-16, 1e-9, -1e-9, 1e-12],
        [1.0, 0.0, 0.0, 1e-200],
        [-0.3, 0.1, -0.9, np.sqrt(1 - 0.09 - 0.01 - 0.81)],
    ]
)


def values_of(name: str, conventions: dict[str, str], q: np.ndarray) -> dict[str, np.ndarray]:
    """Values (batch of N) of the rotations ``q`` in ``name``, through the array path."""
    encoded = core.encode(np.vstack([q, q[:1]]) if len(q) == 1 else q, 3, name, conventions)
    return {field: value[: len(q)] for field, value in encoded.values.items()}


def decode_both(name: str, conventions: dict[str, str], values: dict[str, np.ndarray]) -> None:
    """Row 0 of ``values`` decoded alone, in each one-rotation form, against the batch of two."""
    pair = {field: np.concatenate([value[:1], value[:1]]) for field, value in values.items()}
    batch = core.decode(name, pair, conventions)
    forms: list[tuple[dict[str, Any], bool]] = [
        ({field: value[0] for field, value in values.items()}, True),
        ({field: value[0].tolist() for field, value in values.items()}, True),
        ({field: value[:1] for field, value in values.items()}, False),
        ({field: value[:1].tolist() for field, value in values.items()}, False),
    ]
    for form, single in forms:
        one = core.decode(name, form, conventions)
        assert one.single is single
        close(one.hub, batch.hub[:1])
        assert (one.defect is None) == (batch.defect is None)
        if one.defect is not None and batch.defect is not None:
            # a norm's squares are added in one order on every path; a matrix's Gram entries are not
            close(one.defect, batch.defect[:1])
        hint, expected = one.radians_look_like_degrees, batch.radians_look_like_degrees
        assert (hint is None) == (expected is None)
        if hint is not None and expected is not None:
            np.testing.assert_array_equal(hint, expected[:1])


def encode_both(name: str, conventions: dict[str, str], q: np.ndarray) -> None:
    one = core.encode(q[:1], 3, name, conventions)
    batch = core.encode(np.vstack([q[:1], q[:1]]), 3, name, conventions)
    assert one.values.keys() == batch.values.keys()
    # The scalar path takes libm's atan2, a batch the C kernels' (within an ulp of it): angles agree to 1e-15 rad,
    # which in degrees is 5.7e-14 where an outer angle is the difference of two arctangents near pi.
    per_radian = 180 / np.pi if one.conventions.get("unit") == "deg" else 1.0
    for field, value in one.values.items():
        close(value, batch.values[field][:1], per_radian)
    assert (one.gimbal_locked is None) == (batch.gimbal_locked is None)
    if one.gimbal_locked is not None and batch.gimbal_locked is not None:
        np.testing.assert_array_equal(one.gimbal_locked, batch.gimbal_locked[:1])


@pytest.mark.parametrize(("name", "conventions"), ONE_PATH, ids=IDS)
def test_one_rotation_decodes_as_a_batch_does(name: str, conventions: dict[str, str]) -> None:
    q = np.vstack([EDGES, random_quaternions(40, 7)])
    values = values_of(name, conventions, q)
    for k in range(len(q)):
        decode_both(name, conventions, {field: value[k : k + 1] for field, value in values.items()})


@pytest.mark.parametrize(("name", "conventions"), ONE_PATH, ids=IDS)
def test_one_rotation_encodes_as_a_batch_does(name: str, conventions: dict[str, str]) -> None:
    for q in np.vstack([EDGES, -EDGES, random_quaternions(40, 8)]):
        encode_both(name, conventions, q[None, :])


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(ONE_PATH),
    st.lists(st.floats(-4.0, 4.0, allow_subnormal=True), min_size=4, max_size=4),
)
def test_one_rotation_round_trips_as_a_batch_does(case: tuple[str, dict[str, str]], numbers: list[float]) -> None:
    name, conventions = case
    q = np.array([numbers])
    norm = np.linalg.norm(q)
    if norm < 1e-3:
        return
    q = q / norm
    encode_both(name, conventions, q)
    decode_both(name, conventions, values_of(name, conventions, q))


@pytest.mark.parametrize("conventions", [{"preset": "unreal"}, {"preset": "unity"}, {"preset": "ned"}])
def test_one_rotation_with_continuous_euler_encodes_as_a_batch_does(conventions: dict[str, str]) -> None:
    # One row has nothing to unwrap against: continuous changes neither path, and both keep the output ranges.
    for q in np.vstack([EDGES, random_quaternions(40, 13)]):
        one = core.encode(q[None, :], 3, "euler", conventions, continuous=True)
        batch = core.encode(np.vstack([q, q]), 3, "euler", conventions, continuous=True)
        assert one.continuous and batch.continuous
        close(one.values["angles"], batch.values["angles"][:1])


def test_encoders_with_no_transcendental_function_are_exact() -> None:
    # (The decoders' norms are sums of squares, which numpy's einsum may add in another order: an ulp apart.)
    q = np.vstack([EDGES, -EDGES, random_quaternions(200, 9)])
    for name, conventions in [("quaternion", {"order": "wxyz"}), ("quaternion", {"order": "xyzw"}), ("mrp", {})]:
        for k in range(len(q)):
            encoded = core.encode(q[k : k + 1], 3, name, conventions).values
            batch = core.encode(np.vstack([q[k : k + 1]] * 2), 3, name, conventions).values
            for field, value in encoded.items():
                np.testing.assert_array_equal(value, batch[field][:1])


def test_half_turns_get_the_canonical_axis_on_the_scalar_path() -> None:
    # An axis and its negation at pi are one rotation: one reply, first component beyond the tolerance positive.
    for axis in ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -0.6, 0.8], [1e-17, 0.6, -0.8]):
        hub = core.decode("axis_angle", {"axis": axis, "angle": np.pi}).hub
        out = core.encode(hub, 3, "axis_angle").values
        lead = next(c for c in out["axis"][0] if abs(c) > HALF_TURN_TOLERANCE)
        assert lead > 0
        assert out["angle"][0] == np.pi


@pytest.mark.parametrize(
    ("name", "values", "conventions"),
    [
        ("quaternion", {"quaternion": [1.0, 0.0, 0.0]}, {}),
        ("quaternion", {"quaternion": [0.0, 0.0, 0.0, 0.0]}, {}),
        ("quaternion", {"quaternion": [2.0, 0.0, 0.0, 0.0]}, {}),
        ("quaternion", {"quaternion": [float("nan"), 0.0, 0.0, 1.0]}, {}),
        ("quaternion", {"quaternion": [True, 0.0, 0.0, 0.0]}, {}),
        ("quaternion", {"quaternion": ["1", 0.0, 0.0, 0.0]}, {}),
        ("quaternion", {"quaternion": [1e200, 0.0, 0.0, 0.0]}, {}),
        ("rotation_vector", {"rotation_vector": [float("inf"), 0.0, 0.0]}, {}),
        ("rotation_vector", {"rotation_vector": [[0.1, 0.0, 0.0], [0.2, 0.0, 0.0]]}, {}),
        ("mrp", {"mrp": [6e149, 6e149, 6e149]}, {}),
        ("axis_angle", {"axis": [0.0, 0.0, 0.0], "angle": 1.0}, {}),
        ("axis_angle", {"axis": [1.0, 0.0, 0.0], "angle": [1.0]}, {}),
        ("euler", {"angles": np.array([1.0, 2.0, 3.0], dtype=np.float32)}, {"sequence": "ZYX", "frame": "intrinsic"}),
        ("matrix", {"matrix": [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, {}),  # a reflection
        ("matrix", {"matrix": [[0.866, -0.5, 0.0], [0.5, 0.866, 0.0], [0.0, 0.0, 1.0]]}, {}),  # refined or refused
        ("matrix", {"matrix": [[1e101, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, {}),
        ("matrix", {"matrix": [[1.0, 0.0], [0.0, 1.0]]}, {}),
    ],
)
def test_what_the_scalar_path_declines_goes_to_the_array_path(
    name: str, values: dict[str, Any], conventions: dict[str, str]
) -> None:
    # The scalar path decides no error: it declines, and the array path refuses or handles the input.
    resolved = core.spec(name, conventions)
    declined = {
        "quaternion": lambda: _one.decode_quaternion(values["quaternion"], resolved["order"], 1e-6),
        "rotation_vector": lambda: _one.decode_rotation_vector(values["rotation_vector"], "rad"),
        "mrp": lambda: _one.decode_mrp(values["mrp"]),
        "axis_angle": lambda: _one.decode_axis_angle(values["axis"], values["angle"], "rad", 1e-6),
        "euler": lambda: _one.decode_euler(values["angles"], "ZYX", "intrinsic", "rad"),
        "matrix": lambda: _one.decode_matrix(values["matrix"], "column_vectors", 1e-6),
    }[name]()
    assert declined is None
    try:
        core.decode(name, values, conventions)
    except core.RotationError as error:
        assert error.field  # the array path's full error names the field


@pytest.mark.parametrize("convention", ["column_vectors", "row_vectors"])
def test_one_matrix_is_the_batch_kernels_to_the_last_bit(convention: str) -> None:
    for q in np.vstack([EDGES, random_quaternions(100, 10)]):
        one = core.encode(q[None, :], 3, "matrix", {"convention": convention}).values["matrix"]
        batch = core.encode(np.vstack([q, q]), 3, "matrix", {"convention": convention}).values["matrix"]
        np.testing.assert_array_equal(one, batch[:1])


def test_one_rotation_applied_to_one_vector_as_a_batch_is() -> None:
    rng = np.random.default_rng(11)
    for q, v in zip(
        np.vstack([EDGES, random_quaternions(100, 12)]), rng.normal(size=(len(EDGES) + 100, 3)) * 10, strict=True
    ):
        one = core.apply(q[None, :], v[None, :], 3)
        batch = core.apply(np.vstack([q, q]), np.vstack([v, v]), 3)
        close(one, batch[:1])


def test_one_vector_near_the_float_limit_takes_the_careful_path() -> None:
    q = np.array([[np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)]])  # a quarter turn about z
    v = np.array([[1e308, 1e308, 0.0]])
    np.testing.assert_allclose(core.apply(q, v, 3), [[-1e308, 1e308, 0.0]], rtol=1e-15)


@pytest.mark.parametrize("target", ["rotation_vector", "mrp", "quaternion", "axis_angle"])
@pytest.mark.parametrize("rows", [1, 2])
def test_the_identity_prints_without_negative_zeros(target: str, rows: int) -> None:
    # w = -1 is the identity; its canonical form must print as 0.0, never -0.0, through either path.
    q = np.array([[-1.0, -0.0, 0.0, -0.0]] * rows)
    values = core.convert("quaternion", {"quaternion": q if rows > 1 else q[0]}, target).values
    for value in values.values():
        array = np.asarray(value, dtype=float)
        assert not np.signbit(array[array == 0.0]).any(), (target, value)


#: A unit check's formats: the value's field, its other fields, and the identity in the format.
UNIT_CHECKS = {
    "quaternion": ("quaternion", {}, [1.0, 0.0, 0.0, 0.0]),
    "axis_angle": ("axis", {"angle": 0.3}, [0.0, 0.0, 1.0]),
    "complex_2d": ("complex", {}, [1.0, 0.0]),
}


def _accepted(name: str, rows: list[list[float]], single: bool) -> bool:
    field, others = UNIT_CHECKS[name][:2]
    extra = {key: value if single else [value] * len(rows) for key, value in others.items()}
    try:
        core.decode(name, {field: rows[0] if single else rows, **extra})
    except core.RotationError:
        return False
    return True


@pytest.mark.parametrize("name", list(UNIT_CHECKS))
def test_a_norm_at_the_tolerance_edge_is_decided_alike_on_every_path(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Rows whose norm lies within 3 ulps of 1 + 1e-6 or 1 - 1e-6: accepted or refused alike alone (the scalar
    # path), in a batch of two (numpy's few-row path), in a batch of 100 (the C kernel's fused check) and there on
    # the numpy kernels, as each adds the squares in sum_squares' order. With einsum's order on the few-row path
    # (before), 19 of these 2,000 quaternions, and 19 of the axes, were decided otherwise there (two squares add
    # alike in either order).
    identity = UNIT_CHECKS[name][2]
    rng = np.random.default_rng(31)
    directions = rng.normal(size=(2000, len(identity)))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    edges = np.repeat([1 + 1e-6, 1 - 1e-6], 1000) + rng.integers(-3, 4, 2000) * 2.0**-52
    candidates = (directions * edges[:, None]).tolist()
    decisions = {}
    for path, rows_of in (
        ("alone", lambda x: [x]),
        ("two", lambda x: [x, identity]),
        ("hundred", lambda x: [x] + [identity] * 99),
    ):
        decisions[path] = [_accepted(name, rows_of(x), path == "alone") for x in candidates]
    monkeypatch.setattr(_native, "KERNELS", "numpy")
    decisions["hundred, numpy"] = [_accepted(name, [x] + [identity] * 99, False) for x in candidates]
    assert 200 < sum(decisions["alone"]) < 1800  # both outcomes occur: the edge is where the paths could differ
    for path, decided in decisions.items():
        assert decided == decisions["alone"], (
            path,
            [x for x, a, b in zip(candidates, decided, decisions["alone"], strict=True) if a != b][:3],
        )


@pytest.mark.parametrize("kernels", ["c", "numpy"])
def test_a_rotation_vectors_angle_does_not_depend_on_its_batch(kernels: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # At 1e3 rad an ulp of the angle is 1.1e-13 rad of rotation: the squares of the norm added in another order
    # for a few rows (as einsum adds them) moved the rotation by that much. Every path and batch size now gives
    # the angle of the scalar path, |r| with the squares added in index order.
    from core import _axis_angle

    monkeypatch.setattr(_native, "KERNELS", kernels)
    rng = np.random.default_rng(32)
    vectors = rng.normal(size=(256, 3)) * 10.0 ** rng.uniform(0, 6, (256, 1))
    expected = np.array([np.sqrt((x * x + y * y) + z * z) for x, y, z in vectors.tolist()])
    for size in (1, 2, 63, 64, 256):
        angles = [
            _axis_angle.quaternion_from_rotation_vector(vectors[i : i + size], with_angle=True)[1]
            for i in range(0, 256, size)
        ]
        np.testing.assert_array_equal(np.concatenate(angles), expected)
