"""POST /v1/distance and /v1/mean, against scipy."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from v1_helpers import (
    INVALID_ROTATION,
    SPECS_2D,
    SPECS_3D,
    Api,
    api,
    assert_close,
    assert_problem,
    assert_same_planar,
    assert_same_rotations,
    assert_states_conventions,
    conventions_of,
    planar_object,
    rotation_object,
    spec_id,
    spec_of,
)

IDENTITY = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}


def random_3d(seed: int, count: int) -> ScipyRotation:
    return ScipyRotation.random(count, rng=np.random.default_rng(seed))


def distance(api: Api, a: dict[str, Any], b: dict[str, Any], unit: str | None = None) -> dict[str, Any]:
    body = {"a": a, "b": b} if unit is None else {"a": a, "b": b, "unit": unit}
    reply = api.ok("/v1/distance", body)
    assert reply.pop("warnings") == []  # the inputs here are exact
    return reply


# distance


def test_quarter_turn_in_rad_and_deg(api: Api) -> None:
    quarter = {"format": "axis_angle", "axis": [0, 1, 0], "angle": 90, "unit": "deg"}
    assert_close(distance(api, IDENTITY, quarter), {"angle": math.pi / 2, "unit": "rad"})
    assert_close(distance(api, IDENTITY, quarter, "rad"), {"angle": math.pi / 2, "unit": "rad"})
    assert_close(distance(api, IDENTITY, quarter, "deg"), {"angle": 90, "unit": "deg"})


@pytest.mark.parametrize("spec_b", SPECS_3D, ids=spec_id)
def test_batches_match_scipy_and_are_symmetric(api: Api, spec_b: dict[str, str]) -> None:
    a, b = random_3d(1, 5), random_3d(2, 5)
    expected = np.rad2deg((a.inv() * b).magnitude())
    body_a = rotation_object(a, "quaternion")
    body_b = rotation_object(b, spec_b["format"], **conventions_of(spec_b))
    assert_close(distance(api, body_a, body_b, "deg"), {"angle": expected.tolist(), "unit": "deg"}, atol=1e-7)
    assert_close(distance(api, body_b, body_a, "deg"), {"angle": expected.tolist(), "unit": "deg"}, atol=1e-7)


def test_a_single_rotation_broadcasts(api: Api) -> None:
    a, b = random_3d(3, 1), random_3d(4, 4)
    expected = (a.inv() * b).magnitude()
    single = rotation_object(a, "matrix", single=True)
    assert_close(distance(api, single, rotation_object(b, "quaternion")), {"angle": expected.tolist(), "unit": "rad"})
    assert_close(distance(api, rotation_object(b, "quaternion"), single), {"angle": expected.tolist(), "unit": "rad"})


def test_q_and_minus_q_are_zero_apart(api: Api) -> None:
    q = random_3d(5, 1).as_quat(scalar_first=True)[0]
    assert_close(
        distance(
            api,
            {"format": "quaternion", "quaternion": q.tolist()},
            {"format": "quaternion", "quaternion": (-q).tolist()},
        ),
        {"angle": 0, "unit": "rad"},
        atol=1e-7,
    )


def test_distance_is_in_zero_to_pi(api: Api) -> None:
    body = distance(
        api,
        IDENTITY,
        {"format": "rotation_vector", "rotation_vector": [[0, 0, 3.5], [0, 0, -3.5], [0, 0, np.pi]]},
        "rad",
    )
    assert_close(body, {"angle": [2 * np.pi - 3.5, 2 * np.pi - 3.5, np.pi], "unit": "rad"})


@pytest.mark.parametrize("spec", SPECS_2D, ids=spec_id)
def test_2d_distance_wraps(api: Api, spec: dict[str, str]) -> None:
    a = planar_object(np.deg2rad([10.0, 170.0, 0.0]), spec["format"], **conventions_of(spec))
    b = {"format": "angle_2d", "angle": [-170, -170, 0], "unit": "deg"}
    assert_close(distance(api, a, b, "deg"), {"angle": [180, 20, 0], "unit": "deg"}, atol=1e-9)
    assert_close(distance(api, b, a, "deg"), {"angle": [180, 20, 0], "unit": "deg"}, atol=1e-9)


def test_2d_and_3d_distance_is_422(api: Api) -> None:
    body = assert_problem(
        api.post("/v1/distance", {"a": {"format": "angle_2d", "angle": 1}, "b": IDENTITY}), 422, ["body", "b"]
    )
    assert body["detail"] == "Expected `b` to have the dimension of `a` (2), got 3"


def test_distance_mismatched_batches_is_422(api: Api) -> None:
    body = assert_problem(
        api.post(
            "/v1/distance",
            {"a": rotation_object(random_3d(6, 2), "quaternion"), "b": rotation_object(random_3d(7, 3), "quaternion")},
        ),
        422,
        ["body", "b"],
    )
    assert body["detail"] == (
        "Expected `a` and `b` to hold the same number of items or one of them a single item, got 2 and 3"
    )


def test_distance_invalid_rotation_is_located(api: Api) -> None:
    body = assert_problem(
        api.post(
            "/v1/distance", {"a": IDENTITY, "b": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 0, 0, 0]]}}
        ),
        422,
        ["body", "b", "quaternion", 1],
    )
    assert body["detail"] == "Expected a non-zero quaternion, got |quaternion| = 0"


def test_distance_unit_grad_is_422(api: Api) -> None:
    assert_problem(
        api.post("/v1/distance", {"a": IDENTITY, "b": IDENTITY, "unit": "grad"}),
        422,
        ["body", "unit"],
        message_start=None,
    )


# mean


def mean(
    api: Api, rotation: dict[str, Any], weights: list[float] | None = None, to: dict[str, Any] | None = None
) -> dict[str, Any]:
    body: dict[str, Any] = {"rotation": rotation}
    if weights is not None:
        body["weights"] = weights
    if to is not None:
        body["to"] = to
    return api.ok("/v1/mean", body)


@pytest.mark.parametrize("spec", SPECS_3D, ids=spec_id)
def test_mean_matches_scipy_in_the_input_format(api: Api, spec: dict[str, str]) -> None:
    rotations = random_3d(10, 6)
    body = mean(api, rotation_object(rotations, spec["format"], **conventions_of(spec)))
    expected = rotation_object(rotations.mean(), spec["format"], single=True, **conventions_of(spec_of(spec)))
    assert_close(body, {"rotation": expected, "warnings": []}, atol=1e-9)


def test_weighted_mean_matches_scipy(api: Api) -> None:
    rotations = random_3d(11, 5)
    weights = [0.5, 2.0, 0.0, 1.0, 3.0]
    body = mean(
        api,
        rotation_object(rotations, "quaternion"),
        weights,
        {"format": "euler", "sequence": "zyx", "frame": "intrinsic", "unit": "deg"},
    )
    expected = rotation_object(
        rotations.mean(weights=weights), "euler", single=True, sequence="ZYX", frame="intrinsic", unit="deg"
    )
    assert_close(body, {"rotation": expected, "warnings": []}, atol=1e-9)


def test_mean_of_one_rotation_is_itself(api: Api) -> None:
    body = mean(api, {"format": "axis_angle", "axis": [0, 0, 1], "angle": 40, "unit": "deg"})
    assert_close(
        body, {"rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 40, "unit": "deg"}, "warnings": []}
    )


def test_mean_of_euler_is_not_the_mean_of_angles(api: Api) -> None:
    rotation = {
        "format": "euler",
        "angles": [[10, 0, 0], [20, 0, 0], [30, 5, 0]],
        "sequence": "ZYX",
        "frame": "intrinsic",
        "unit": "deg",
    }
    body = mean(api, rotation, [1, 1, 2])
    expected = ScipyRotation.from_euler("ZYX", rotation["angles"], degrees=True).mean(weights=[1, 1, 2])
    assert_close(body["rotation"], {**rotation, "angles": expected.as_euler("ZYX", degrees=True).tolist()})


def test_2d_mean(api: Api) -> None:
    body = mean(api, {"format": "angle_2d", "angle": [170, -170], "unit": "deg"})
    assert_close(body, {"rotation": {"format": "angle_2d", "angle": 180, "unit": "deg"}, "warnings": []})
    body = mean(api, {"format": "complex_2d", "complex": [[1, 0], [0, 1]]}, [1, 0], {"format": "angle_2d"})
    assert_close(body, {"rotation": {"format": "angle_2d", "angle": 0, "unit": "rad"}, "warnings": []})
    assert_states_conventions(mean(api, planar_object([0.1, 0.2], "matrix_2d"))["rotation"], {"format": "matrix_2d"})


def test_mean_keeps_normalized_warnings(api: Api) -> None:
    body = mean(api, {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [2, 0, 0, 0]], "normalize": True})
    assert_close(body["rotation"], {"format": "quaternion", "quaternion": [1, 0, 0, 0], "order": "wxyz"})
    assert [(w["code"], w["index"]) for w in body["warnings"]] == [("normalized", 1)]


def test_mismatched_weights_are_422(api: Api) -> None:
    body = assert_problem(
        api.post("/v1/mean", {"rotation": rotation_object(random_3d(12, 3), "quaternion"), "weights": [1, 2]}),
        422,
        ["body", "weights"],
    )
    assert body["detail"] == "Expected one weight per rotation (3), got 2 weights"


def test_negative_weights_are_422(api: Api) -> None:
    body = assert_problem(
        api.post("/v1/mean", {"rotation": rotation_object(random_3d(13, 3), "quaternion"), "weights": [1, -0.5, 2]}),
        422,
        ["body", "weights", 1],
    )
    assert body["detail"] == "Expected non-negative weights, got -0.5"


@pytest.mark.parametrize(
    "rotation",
    [rotation_object(random_3d(14, 2), "quaternion"), {"format": "angle_2d", "angle": [10, 20], "unit": "deg"}],
    ids=["3d", "2d"],
)
def test_all_zero_weights_are_422(api: Api, rotation: dict[str, Any]) -> None:
    detail = "Expected at least one positive weight, got all zero"
    body = assert_problem(
        api.post("/v1/mean", {"rotation": rotation, "weights": [0, 0]}),
        422,
        ["body", "weights"],
        problem_type=INVALID_ROTATION,
    )
    assert (body["detail"], body["errors"]) == (detail, [{"loc": ["body", "weights"], "message": detail}])


def test_empty_weights_are_422(api: Api) -> None:
    assert_problem(
        api.post("/v1/mean", {"rotation": rotation_object(random_3d(15, 2), "quaternion"), "weights": []}),
        422,
        ["body", "weights"],
        message_start=None,
    )


UNIQUE_MEAN = "Expected rotations with a unique mean, got "
NOT_UNIQUE = {
    "3d-identity-and-half-turn": (
        {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 0, 0, 1]]},
        None,
        UNIQUE_MEAN + "the two largest eigenvalues of sum w q q^T (1 and 1, 0 apart, weights scaled to a largest of 1) "
        "equal within 3.55e-15 (MEAN_RESOLUTION * N * sum w)",
    ),
    "3d-axis-angle-huge-weights": (
        {"format": "axis_angle", "axis": [[0, 0, 1], [0, 0, 1]], "angle": [0, 180], "unit": "deg"},
        [1.7e308, 1.7e308],
        None,
    ),
    "3d-euler-subnormal-weights": (
        {"format": "euler", "angles": [[0, 0, 0], [180, 0, 0]], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
        [5e-324, 5e-324],
        None,
    ),
    "3d-half-turns-about-x-and-y": (
        {"format": "matrix", "matrix": [np.diag([1.0, -1, -1]).tolist(), np.diag([-1.0, 1, -1]).tolist()]},
        [2, 2],
        None,
    ),
    "2d-angle": (
        {"format": "angle_2d", "angle": [0, 180], "unit": "deg"},
        None,
        UNIQUE_MEAN + "a weighted sum of complex numbers of length 1.22e-16 (weights scaled to a largest of 1, "
        "summing to 2), within 3.55e-15 of zero (MEAN_RESOLUTION * N * sum w): they cancel out",
    ),
    "2d-matrix-huge-weights": (planar_object(np.array([0.3, 0.3 + np.pi]), "matrix_2d"), [1.7e308, 1.7e308], None),
    "2d-three-thirds": (
        {
            "format": "complex_2d",
            "complex": planar_object(np.array([0, 2 * np.pi / 3, -2 * np.pi / 3]), "complex_2d")["complex"],
        },
        [5e-324] * 3,
        None,
    ),
}


@pytest.mark.parametrize(("rotation", "weights", "detail"), NOT_UNIQUE.values(), ids=NOT_UNIQUE)
def test_mean_that_is_not_unique_is_422(
    api: Api, rotation: dict[str, Any], weights: list[float] | None, detail: str | None
) -> None:
    """Regression: the identity and a half turn about z answered an arbitrary rotation about z (200) in 3D."""
    request: dict[str, Any] = {"rotation": rotation} if weights is None else {"rotation": rotation, "weights": weights}
    body = assert_problem(
        api.post("/v1/mean", request),
        422,
        ["body", "rotation"],
        message_start=UNIQUE_MEAN,
        problem_type=INVALID_ROTATION,
    )
    assert body["errors"] == [{"loc": ["body", "rotation"], "message": body["detail"]}]
    if detail is not None:
        assert body["detail"] == detail
    else:
        assert body["detail"].endswith(
            "(MEAN_RESOLUTION * N * sum w)"
            if rotation["format"] in SPECS_3D_FORMATS
            else "(MEAN_RESOLUTION * N * sum w): they cancel out"
        ), body["detail"]


SPECS_3D_FORMATS = {spec["format"] for spec in SPECS_3D}
#: Weights whose sum overflows, and subnormal ones: only their ratio (1) counts.
EXTREME_WEIGHTS = [1.7e308, 5e-324, 1e-320]
TWO_ABOUT_X = {"format": "axis_angle", "axis": [[1, 0, 0], [1, 0, 0]], "angle": [0, 90], "unit": "deg"}


@pytest.mark.parametrize("weight", EXTREME_WEIGHTS)
def test_mean_with_extreme_weights_is_45_deg_about_x(api: Api, weight: float) -> None:
    """Regression: 1.7e308 weights answered 180 deg about z, and 5e-324 ones 63.4 deg about x."""
    body = mean(api, TWO_ABOUT_X, [weight, weight])
    assert_close(
        body, {"rotation": {"format": "axis_angle", "axis": [1, 0, 0], "angle": 45, "unit": "deg"}, "warnings": []}
    )
    flat = mean(api, {"format": "angle_2d", "angle": [0, 90], "unit": "deg"}, [weight, weight])
    assert_close(flat, {"rotation": {"format": "angle_2d", "angle": 45, "unit": "deg"}, "warnings": []})


def unit_defect(rotation: dict[str, Any]) -> float | None:
    """How far an output is from a unit quaternion, unit complex number or orthogonal matrix; None for the formats
    that hold no redundant numbers."""
    fmt = rotation["format"]
    if fmt in ("quaternion", "complex_2d", "spinor_2d"):
        return abs(float(np.linalg.norm(rotation[{"complex_2d": "complex", "spinor_2d": "spinor"}.get(fmt, fmt)])) - 1)
    if fmt in ("matrix", "matrix_2d"):
        m = np.asarray(rotation["matrix"], dtype=float)
        return float(np.linalg.norm(m.T @ m - np.eye(len(m))))
    return None


@pytest.mark.parametrize("weight", [*EXTREME_WEIGHTS, 1.0])
@pytest.mark.parametrize("spec", SPECS_3D + SPECS_2D, ids=spec_id)
def test_each_mean_output_is_a_valid_input(api: Api, spec: dict[str, str], weight: float) -> None:
    """Regression: in 2D subnormal weights answered the complex number (1, 1), a non-orthogonal matrix_2d that
    the API then refused as input. Every output is unit to machine precision, and fed back it is the same."""
    if spec["format"] in SPECS_3D_FORMATS:
        rotations = ScipyRotation.from_rotvec([[0.3, -0.2, 0.1], [0.5, 0.4, -1.0], [-0.1, 0.2, 0.6]])
        rotation = rotation_object(rotations, "quaternion")
        expected = rotation_object(rotations.mean(), "quaternion", single=True)
    else:
        angles = np.array([0.3, 1.2, 2.0])
        rotation = planar_object(angles, "complex_2d")
        expected = planar_object(np.array([np.angle(np.exp(1j * angles).sum())]), "complex_2d", single=True)
    body = mean(api, rotation, [weight] * 3, spec)
    output = body["rotation"]
    assert body["warnings"] == []
    assert_states_conventions(output, spec)
    if spec["format"] in SPECS_3D_FORMATS:
        assert_same_rotations(output, expected, atol=1e-15)
    else:
        assert_same_planar(output, expected, atol=1e-14)
    defect = unit_defect(output)  # a matrix carries the rounding of its nine products: twice the room
    limit = (8 if output["format"] in ("matrix", "matrix_2d") else 4) * np.finfo(float).eps
    assert defect is None or defect <= limit, defect
    # fed back: the mean of one rotation is itself, and a conversion to the same format too
    assert_close(mean(api, output), {"rotation": output, "warnings": []}, atol=1e-12)
    assert_close(
        api.ok("/v1/convert", {"rotation": output, "to": spec}), {"rotation": output, "warnings": []}, atol=1e-12
    )


def test_distance_passes_on_the_warnings_of_a_and_b(api: Api) -> None:
    a = {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90}  # radians that look like degrees
    b = {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 0, 0, 3]], "normalize": True}
    reply = api.ok("/v1/distance", {"a": a, "b": b})
    assert [(w["code"], w["index"]) for w in reply["warnings"]] == [
        ("angle_looks_like_degrees", None),
        ("normalized", 1),
    ]
    assert reply["warnings"][0]["message"].startswith("The rotation `a` has an angle above 2 pi in `unit: rad`")
    assert reply["warnings"][1]["message"].startswith("The rotation `b` was normalized: | |q| - 1 | = 2")
