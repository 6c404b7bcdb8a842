"""POST /v1/distance and /v1/mean, against scipy."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from v1_helpers import (SPECS_2D, SPECS_3D, Api, api, assert_close, assert_problem,  # noqa: F401
                        assert_states_conventions, conventions_of, planar_object, rotation_object, spec_id, spec_of)

IDENTITY = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}


def random_3d(seed: int, count: int) -> ScipyRotation:
    return ScipyRotation.random(count, rng=np.random.default_rng(seed))


def distance(api: Api, a: dict[str, Any], b: dict[str, Any], unit: str | None = None) -> dict[str, Any]:
    body = {"a": a, "b": b} if unit is None else {"a": a, "b": b, "unit": unit}
    return api.ok("/v1/distance", body)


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
    assert_close(distance(api, {"format": "quaternion", "quaternion": q.tolist()},
                          {"format": "quaternion", "quaternion": (-q).tolist()}), {"angle": 0, "unit": "rad"},
                 atol=1e-7)


def test_distance_is_in_zero_to_pi(api: Api) -> None:
    body = distance(api, IDENTITY, {"format": "rotation_vector", "rotation_vector": [[0, 0, 3.5], [0, 0, -3.5],
                                                                                     [0, 0, np.pi]]}, "rad")
    assert_close(body, {"angle": [2 * np.pi - 3.5, 2 * np.pi - 3.5, np.pi], "unit": "rad"})


@pytest.mark.parametrize("spec", SPECS_2D, ids=spec_id)
def test_2d_distance_wraps(api: Api, spec: dict[str, str]) -> None:
    a = planar_object(np.deg2rad([10.0, 170.0, 0.0]), spec["format"], **conventions_of(spec))
    b = {"format": "angle_2d", "angle": [-170, -170, 0], "unit": "deg"}
    assert_close(distance(api, a, b, "deg"), {"angle": [180, 20, 0], "unit": "deg"}, atol=1e-9)
    assert_close(distance(api, b, a, "deg"), {"angle": [180, 20, 0], "unit": "deg"}, atol=1e-9)


def test_2d_and_3d_distance_is_422(api: Api) -> None:
    body = assert_problem(api.post("/v1/distance", {"a": {"format": "angle_2d", "angle": 1}, "b": IDENTITY}), 422,
                          ["body", "b"])
    assert body["detail"] == "Expected `b` to have the dimension of `a` (2), got 3"


def test_distance_mismatched_batches_is_422(api: Api) -> None:
    body = assert_problem(api.post("/v1/distance", {
        "a": rotation_object(random_3d(6, 2), "quaternion"), "b": rotation_object(random_3d(7, 3), "quaternion")}),
        422, ["body", "b"])
    assert body["detail"] == ("Expected `a` and `b` to hold the same number of items or one of them a single item, "
                              "got 2 and 3")


def test_distance_invalid_rotation_is_located(api: Api) -> None:
    body = assert_problem(api.post("/v1/distance", {"a": IDENTITY, "b": {
        "format": "quaternion", "quaternion": [[1, 0, 0, 0], [0, 0, 0, 0]]}}), 422, ["body", "b", "quaternion", 1])
    assert body["detail"] == "Expected a non-zero quaternion, got |quaternion| = 0"


def test_distance_unit_grad_is_422(api: Api) -> None:
    assert_problem(api.post("/v1/distance", {"a": IDENTITY, "b": IDENTITY, "unit": "grad"}), 422, ["body", "unit"],
                   message_start=None)


# mean

def mean(api: Api, rotation: dict[str, Any], weights: list[float] | None = None,
         to: dict[str, Any] | None = None) -> dict[str, Any]:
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
    body = mean(api, rotation_object(rotations, "quaternion"), weights, {"format": "euler", "sequence": "zyx",
                                                                         "frame": "intrinsic", "unit": "deg"})
    expected = rotation_object(rotations.mean(weights=weights), "euler", single=True, sequence="ZYX",
                               frame="intrinsic", unit="deg")
    assert_close(body, {"rotation": expected, "warnings": []}, atol=1e-9)


def test_mean_of_one_rotation_is_itself(api: Api) -> None:
    body = mean(api, {"format": "axis_angle", "axis": [0, 0, 1], "angle": 40, "unit": "deg"})
    assert_close(body, {"rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 40, "unit": "deg"},
                        "warnings": []})


def test_mean_of_euler_is_not_the_mean_of_angles(api: Api) -> None:
    rotation = {"format": "euler", "angles": [[10, 0, 0], [20, 0, 0], [30, 5, 0]], "sequence": "ZYX",
                "frame": "intrinsic", "unit": "deg"}
    body = mean(api, rotation, [1, 1, 2])
    expected = ScipyRotation.from_euler("ZYX", rotation["angles"], degrees=True).mean(weights=[1, 1, 2])
    assert_close(body["rotation"], {**rotation, "angles": expected.as_euler("ZYX", degrees=True).tolist()})


def test_2d_mean(api: Api) -> None:
    body = mean(api, {"format": "angle_2d", "angle": [170, -170], "unit": "deg"})
    assert_close(body, {"rotation": {"format": "angle_2d", "angle": 180, "unit": "deg"}, "warnings": []})
    body = mean(api, {"format": "complex_2d", "complex": [[1, 0], [0, 1]]}, [1, 0], {"format": "angle_2d"})
    assert_close(body, {"rotation": {"format": "angle_2d", "angle": 0, "unit": "rad"}, "warnings": []})
    assert_states_conventions(mean(api, planar_object([0.1, 0.2], "matrix_2d"))["rotation"],
                              {"format": "matrix_2d"})


def test_mean_keeps_normalized_warnings(api: Api) -> None:
    body = mean(api, {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [2, 0, 0, 0]], "normalize": True})
    assert_close(body["rotation"], {"format": "quaternion", "quaternion": [1, 0, 0, 0], "order": "wxyz"})
    assert [(w["code"], w["index"]) for w in body["warnings"]] == [("normalized", 1)]


def test_mismatched_weights_are_422(api: Api) -> None:
    body = assert_problem(api.post("/v1/mean", {"rotation": rotation_object(random_3d(12, 3), "quaternion"),
                                                "weights": [1, 2]}), 422, ["body", "weights"])
    assert body["detail"] == "Expected one weight per rotation (3), got 2 weights"


def test_negative_weights_are_422(api: Api) -> None:
    body = assert_problem(api.post("/v1/mean", {"rotation": rotation_object(random_3d(13, 3), "quaternion"),
                                                "weights": [1, -0.5, 2]}), 422, ["body", "weights", 1])
    assert body["detail"] == "Expected non-negative weights, got -0.5"


def test_all_zero_weights_are_422(api: Api) -> None:
    body = assert_problem(api.post("/v1/mean", {"rotation": rotation_object(random_3d(14, 2), "quaternion"),
                                                "weights": [0, 0]}), 422, ["body", "weights"])
    assert body["detail"] == "Expected at least one positive weight, got all zero"


def test_empty_weights_are_422(api: Api) -> None:
    assert_problem(api.post("/v1/mean", {"rotation": rotation_object(random_3d(15, 2), "quaternion"),
                                         "weights": []}), 422, ["body", "weights"], message_start=None)


def test_2d_rotations_that_cancel_have_no_mean(api: Api) -> None:
    body = assert_problem(api.post("/v1/mean", {"rotation": {"format": "angle_2d", "angle": [0, 180],
                                                             "unit": "deg"}}), 422, ["body", "rotation"])
    assert body["detail"].startswith("Expected rotations whose mean is defined"), body["detail"]
