"""POST /v1/convert-many: one rotation (or batch) to many targets, each result what a convert to it alone gives."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from service.models import MAX_TARGETS
from v1_helpers import (
    BATCH_TOO_LARGE,
    INVALID_ROTATION,
    SPECS_2D,
    SPECS_3D,
    VALIDATION_ERROR,
    Api,
    api,
    assert_problem,
    planar_object,
    rotation_object,
    small_batch_api,
)

__all__ = ["api", "small_batch_api"]  # fixtures

EVERY_TARGET = [*SPECS_3D, *SPECS_2D]
INPUT_WARNINGS = {"normalized", "angle_looks_like_degrees"}
ABOUT_Z = ScipyRotation.from_euler("z", [[10], [170]], degrees=True)


def alone(api: Api, rotation: dict[str, Any], target: dict[str, str]) -> dict[str, Any]:
    """What POST /v1/convert answers for ``rotation`` to ``target``: its body, or its problem's fields, located
    as it locates them (at the rotation: the result's place in the list names the target)."""
    response = api.post("/v1/convert", {"rotation": rotation, "to": target})
    body = response.json()
    if response.status_code != 200:
        problem = {key: body[key] for key in ("type", "title", "status", "detail", "errors")}
        assert all(e["loc"][:2] == ["body", "rotation"] for e in body["errors"]), body
        return {"rotation": None, "warnings": [], "problem": problem}
    own = [w for w in body["warnings"] if w["code"] not in INPUT_WARNINGS]
    return {"rotation": body["rotation"], "warnings": own, "problem": None}


@pytest.mark.parametrize(
    "rotation",
    [
        rotation_object(ScipyRotation.from_euler("zyx", [30, 40, 20], degrees=True), "quaternion", single=True),
        rotation_object(ScipyRotation.random(4, rng=np.random.default_rng(0)), "matrix"),
        rotation_object(ABOUT_Z, "euler", sequence="ZYX", frame="intrinsic"),
        planar_object(np.array([0.5, -2.0, 3.0]), "angle_2d"),
        {"format": "euler", "angles": [10, 90, 20], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
    ],
    ids=["tilted-single", "tilted-batch", "about-z-batch", "planar-batch", "gimbal-lock"],
)
def test_each_result_is_what_convert_to_that_target_alone_sends(api: Api, rotation: dict[str, Any]) -> None:
    body = api.ok("/v1/convert-many", {"rotation": rotation, "to": EVERY_TARGET})
    assert body["results"] == [alone(api, rotation, target) for target in EVERY_TARGET]
    assert body["warnings"] == []


def test_a_3d_rotation_not_about_z_has_a_problem_for_each_2d_target_only(api: Api) -> None:
    rotation = {"format": "euler", "angles": [30, 40, 20], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}
    body = api.ok("/v1/convert-many", {"rotation": rotation, "to": EVERY_TARGET})
    failed = [
        target["format"] for target, result in zip(EVERY_TARGET, body["results"], strict=True) if result["problem"]
    ]
    assert failed == [spec["format"] for spec in SPECS_2D]
    problem = body["results"][len(SPECS_3D)]["problem"]
    assert problem["type"] == INVALID_ROTATION and problem["status"] == 422
    assert problem["errors"] == [{"loc": ["body", "rotation"], "message": problem["detail"]}]  # as convert says
    assert problem["detail"].startswith("Expected a rotation about the z axis to convert to 2D")


def test_the_inputs_warnings_come_once_not_once_per_target(api: Api) -> None:
    rotation = {"format": "euler", "angles": [30, 40, 20], "sequence": "ZYX", "frame": "intrinsic", "unit": "rad"}
    body = api.ok("/v1/convert-many", {"rotation": rotation, "to": SPECS_3D})
    single = api.ok("/v1/convert", {"rotation": rotation, "to": SPECS_3D[0]})
    assert body["warnings"] == single["warnings"]
    assert [w["code"] for w in body["warnings"]] == ["angle_looks_like_degrees"]
    assert all(result["warnings"] == [] for result in body["results"])


def test_an_invalid_input_fails_the_whole_request_as_convert_does(api: Api) -> None:
    rotation = {"format": "quaternion", "quaternion": [1, 0, 0, 1]}
    response = api.post("/v1/convert-many", {"rotation": rotation, "to": SPECS_3D})
    body = assert_problem(response, 422, ["body", "rotation", "quaternion"], problem_type=INVALID_ROTATION)
    single = api.post("/v1/convert", {"rotation": rotation, "to": SPECS_3D[0]}).json()
    assert body["detail"] == single["detail"] and body["errors"] == single["errors"]


@pytest.mark.parametrize(("count", "message"), [(0, "Expected at least 1 item"), (MAX_TARGETS + 1, "Expected at most")])
def test_the_number_of_targets_is_bounded(api: Api, count: int, message: str) -> None:
    body = {"rotation": {"format": "angle_2d", "angle": 0}, "to": [{"format": "complex_2d"}] * count}
    problem = assert_problem(api.post("/v1/convert-many", body), 422, ["body", "to"], problem_type=VALIDATION_ERROR)
    assert problem["errors"][0]["message"].startswith(message), problem


def test_rotations_times_targets_is_bounded_by_max_batch(small_batch_api: Api) -> None:
    # MAX_BATCH is 3: two rotations to one target pass, to two targets (four results) do not.
    rotation = {"format": "angle_2d", "angle": [0, 1]}
    small_batch_api.ok("/v1/convert-many", {"rotation": rotation, "to": [{"format": "complex_2d"}]})
    response = small_batch_api.post("/v1/convert-many", {"rotation": rotation, "to": [{"format": "complex_2d"}] * 2})
    assert_problem(response, 413, ["body", "to"], problem_type=BATCH_TOO_LARGE)
