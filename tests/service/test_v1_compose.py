"""POST /v1/compose and /v1/inverse: order, broadcasting, defaults of `to`, and their errors."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from v1_helpers import (
    SPECS_2D,
    SPECS_3D,
    Api,
    api,
    assert_close,
    assert_problem,
    assert_same_planar,
    assert_states_conventions,
    conventions_of,
    planar_object,
    rotation_object,
    spec_id,
    spec_of,
)

Z90 = {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"}
X90 = {"format": "axis_angle", "axis": [1, 0, 0], "angle": 90, "unit": "deg"}
S = math.sqrt(0.5)


def compose(api: Api, *rotations: dict[str, Any], to: dict[str, Any] | None = None) -> dict[str, Any]:
    body: dict[str, Any] = {"rotations": list(rotations)}
    if to is not None:
        body["to"] = to
    return api.ok("/v1/compose", body)


def random_3d(seed: int, count: int) -> ScipyRotation:
    return ScipyRotation.random(count, rng=np.random.default_rng(seed))


# compose


def test_first_rotation_is_applied_first(api: Api) -> None:
    """90 deg about z, then 90 deg about x: x goes to y, then y to z."""
    body = compose(api, Z90, X90, to={"format": "matrix"})
    assert_close(
        body,
        {
            "rotation": {
                "format": "matrix",
                "matrix": [[0, -1, 0], [0, 0, -1], [1, 0, 0]],
                "convention": "column_vectors",
            },
            "warnings": [],
        },
        atol=1e-12,
    )
    rotated = api.ok("/v1/apply", {"rotation": body["rotation"], "vectors": [1, 0, 0]})
    assert_close(rotated, {"vectors": [0, 0, 1], "warnings": []}, atol=1e-12)
    other_order = compose(api, X90, Z90, to={"format": "matrix"})["rotation"]
    assert_close(
        api.ok("/v1/apply", {"rotation": other_order, "vectors": [1, 0, 0]}),
        {"vectors": [0, 1, 0], "warnings": []},
        atol=1e-12,
    )


def test_to_defaults_to_the_first_rotations_format_and_conventions(api: Api) -> None:
    first = {"format": "euler", "angles": [10, 20, 30], "sequence": "xyz", "frame": "extrinsic", "unit": "deg"}
    second = {"format": "quaternion", "quaternion": [0, 0, 0, 1], "order": "xyzw"}
    body = compose(api, first, second)
    expected = ScipyRotation.from_quat([0, 0, 0, 1]) * ScipyRotation.from_euler("xyz", [10, 20, 30], degrees=True)
    assert_close(
        body,
        {
            "rotation": {
                "format": "euler",
                "angles": expected.as_euler("xyz", degrees=True).tolist(),
                "sequence": "XYZ",
                "frame": "extrinsic",
                "unit": "deg",
            },
            "warnings": [],
        },
    )

    body = compose(api, second, first)
    assert_close(
        body["rotation"],
        {
            "format": "quaternion",
            "order": "xyzw",
            "quaternion": (
                ScipyRotation.from_euler("xyz", [10, 20, 30], degrees=True) * ScipyRotation.from_quat([0, 0, 0, 1])
            )
            .as_quat(canonical=True)
            .tolist(),
        },
    )


def test_a_single_member_composes_to_itself(api: Api) -> None:
    body = compose(api, Z90)
    assert_close(
        body, {"rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"}, "warnings": []}
    )


@pytest.mark.parametrize("target", SPECS_3D, ids=spec_id)
def test_three_batches_match_scipy(api: Api, target: dict[str, str]) -> None:
    a, b, c = random_3d(1, 4), random_3d(2, 4), random_3d(3, 4)
    body = compose(
        api,
        rotation_object(a, "quaternion"),
        rotation_object(b, "matrix"),
        rotation_object(c, "rotation_vector"),
        to=target,
    )
    expected = rotation_object(c * b * a, target["format"], **conventions_of(spec_of(target)))
    assert_close(body, {"rotation": expected, "warnings": []})


def test_single_members_broadcast_over_a_batch(api: Api) -> None:
    batch = random_3d(4, 3)
    body = compose(api, Z90, rotation_object(batch, "quaternion"), X90, to={"format": "quaternion"})
    z90 = ScipyRotation.from_rotvec([0, 0, np.pi / 2])
    x90 = ScipyRotation.from_rotvec([np.pi / 2, 0, 0])
    assert_close(body, {"rotation": rotation_object(x90 * batch * z90, "quaternion", order="wxyz"), "warnings": []})


def test_single_members_give_a_single_result(api: Api) -> None:
    body = compose(api, Z90, Z90, to={"format": "quaternion"})
    assert_close(body["rotation"]["quaternion"], [0, 0, 0, 1], atol=1e-12)


@pytest.mark.parametrize("source", SPECS_2D, ids=spec_id)
def test_2d_composition_adds_angles_and_wraps(api: Api, source: dict[str, str]) -> None:
    first = planar_object(np.deg2rad([170.0, 10.0]), source["format"], **conventions_of(source))
    second = planar_object(np.deg2rad([20.0]), source["format"], single=True, **conventions_of(source))
    body = compose(api, first, second, to={"format": "angle_2d", "unit": "deg"})
    assert_close(body, {"rotation": {"format": "angle_2d", "angle": [-170, 30], "unit": "deg"}, "warnings": []})
    default_to = compose(api, first, second)
    assert_states_conventions(default_to["rotation"], source)
    assert_same_planar(default_to["rotation"], {"format": "angle_2d", "angle": [-170, 30], "unit": "deg"})


def test_2d_composition_commutes(api: Api) -> None:
    a = {"format": "angle_2d", "angle": 30, "unit": "deg"}
    b = {"format": "complex_2d", "complex": [0, 1]}
    expected = {"rotation": {**a, "angle": 120}, "warnings": []}
    assert_close(compose(api, a, b), expected)
    assert_close(compose(api, b, a, to={"format": "angle_2d", "unit": "deg"}), expected)


def test_2d_compose_to_3d(api: Api) -> None:
    body = compose(
        api,
        {"format": "angle_2d", "angle": 45, "unit": "deg"},
        {"format": "angle_2d", "angle": 45, "unit": "deg"},
        to={"format": "quaternion"},
    )
    assert_close(
        body, {"rotation": {"format": "quaternion", "quaternion": [S, 0, 0, S], "order": "wxyz"}, "warnings": []}
    )


def test_normalized_members_warn_with_their_position(api: Api) -> None:
    body = compose(api, Z90, {"format": "quaternion", "quaternion": [[2, 0, 0, 0], [1, 0, 0, 0]], "normalize": True})
    (warning,) = body["warnings"]
    assert (warning["code"], warning["index"]) == ("normalized", 0)
    assert warning["message"].startswith("The rotations[1] was normalized"), warning["message"]


def test_mismatched_batch_lengths_are_422(api: Api) -> None:
    body = assert_problem(
        api.post(
            "/v1/compose",
            {
                "rotations": [
                    rotation_object(random_3d(5, 2), "quaternion"),
                    Z90,
                    rotation_object(random_3d(6, 3), "quaternion"),
                ]
            },
        ),
        422,
        ["body", "rotations"],
    )
    assert body["detail"] == "Expected every member to hold one rotation or the same number N, got lengths [2, 1, 3]"


@pytest.mark.parametrize(
    ("rotations", "index", "dimensions"),
    [
        ([Z90, {"format": "angle_2d", "angle": 1}], 1, (3, 2)),
        ([{"format": "complex_2d", "complex": [1, 0]}, {"format": "angle_2d", "angle": 1}, X90], 2, (2, 3)),
    ],
    ids=["3d-then-2d", "2d-then-3d"],
)
def test_2d_3d_mix_is_422_naming_the_member(
    api: Api, rotations: list[dict[str, Any]], index: int, dimensions: tuple[int, int]
) -> None:
    body = assert_problem(api.post("/v1/compose", {"rotations": rotations}), 422, ["body", "rotations", index])
    assert body["detail"] == (
        f"Expected every rotation to have dimension {dimensions[0]}, got dimension "
        f"{dimensions[1]} at rotations[{index}]"
    )


def test_an_invalid_member_is_located(api: Api) -> None:
    response = api.post(
        "/v1/compose",
        {"rotations": [Z90, {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]]}]},
    )
    body = assert_problem(response, 422, ["body", "rotations", 1, "quaternion", 2])
    assert body["detail"] == "Expected a non-zero quaternion, got |quaternion| = 0"


def test_no_rotations_is_422(api: Api) -> None:
    assert_problem(api.post("/v1/compose", {"rotations": []}), 422, ["body", "rotations"], message_start=None)


def test_a_3d_result_with_a_tilt_cannot_be_2d(api: Api) -> None:
    body = assert_problem(
        api.post("/v1/compose", {"rotations": [Z90, X90], "to": {"format": "angle_2d"}}), 422, ["body", "to"]
    )
    assert body["detail"].startswith("Expected a rotation about the z axis"), body["detail"]


# inverse


def inverse(api: Api, rotation: dict[str, Any], to: dict[str, Any] | None = None) -> dict[str, Any]:
    return api.ok("/v1/inverse", {"rotation": rotation} if to is None else {"rotation": rotation, "to": to})


@pytest.mark.parametrize("single", [True, False], ids=["single", "batch"])
@pytest.mark.parametrize("source", SPECS_3D, ids=spec_id)
def test_inverse_defaults_to_the_input_format_and_matches_scipy(api: Api, source: dict[str, str], single: bool) -> None:
    rotations = random_3d(7, 4)
    body = inverse(api, rotation_object(rotations, source["format"], single=single, **conventions_of(source)))
    expected = rotation_object(rotations.inv(), source["format"], single=single, **conventions_of(spec_of(source)))
    assert_close(body, {"rotation": expected, "warnings": []})


@pytest.mark.parametrize("source", SPECS_3D + SPECS_2D, ids=spec_id)
def test_composing_with_the_inverse_is_the_identity(api: Api, source: dict[str, str]) -> None:
    if source in SPECS_3D:
        rotation = rotation_object(random_3d(8, 4), source["format"], **conventions_of(source))
    else:
        rotation = planar_object(
            np.random.default_rng(8).uniform(-np.pi, np.pi, 4), source["format"], **conventions_of(source)
        )
    inverted = inverse(api, rotation)["rotation"]
    for rotations in ([rotation, inverted], [inverted, rotation]):
        body = compose(api, *rotations, to={"format": "quaternion"})
        q = np.array(body["rotation"]["quaternion"])
        assert_close(np.abs(q).tolist(), [[1, 0, 0, 0]] * 4, atol=1e-9)


def test_inverse_with_to(api: Api) -> None:
    body = inverse(api, Z90, {"format": "quaternion", "order": "xyzw"})
    assert_close(
        body, {"rotation": {"format": "quaternion", "quaternion": [0, 0, -S, S], "order": "xyzw"}, "warnings": []}
    )


def test_inverse_of_a_2d_angle_negates_it(api: Api) -> None:
    body = inverse(api, {"format": "angle_2d", "angle": [30, -180, 0], "unit": "deg"})
    assert_close(body, {"rotation": {"format": "angle_2d", "angle": [-30, 180, 0], "unit": "deg"}, "warnings": []})


def test_inverse_of_an_invalid_rotation_is_422(api: Api) -> None:
    body = assert_problem(
        api.post("/v1/inverse", {"rotation": {"format": "matrix", "matrix": [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]}}),
        422,
        ["body", "rotation", "matrix"],
    )
    assert body["detail"] == "Expected a rotation matrix with det = +1, got det = -1 (a reflection)"


def test_inverse_keeps_the_normalized_warning(api: Api) -> None:
    body = inverse(api, {"format": "quaternion", "quaternion": [0, 0, 0, 3], "normalize": True})
    assert_close(body["rotation"], {"format": "quaternion", "quaternion": [0, 0, 0, 1], "order": "wxyz"})
    assert [(w["code"], w["index"]) for w in body["warnings"]] == [("normalized", None)]


def test_a_long_list_of_members_composes_as_scipy_does_and_names_its_members(api: Api) -> None:
    # 200 members, one-rotation ones decoded a group at a time and multiplied as a tree, with a batch among them:
    # the product is scipy's, and a member's warning or error still names it.
    rng = np.random.default_rng(7)
    singles = ScipyRotation.random(200, rng=rng)
    batch = ScipyRotation.random(3, rng=rng)
    members: list[dict[str, Any]] = [rotation_object(singles[i], "quaternion", single=True) for i in range(200)]
    members[7] = rotation_object(singles[7], "matrix", single=True)  # another format, another group
    members[100] = rotation_object(batch, "quaternion")
    members[150] = {**members[150], "quaternion": [2 * x for x in members[150]["quaternion"]], "normalize": True}
    reply = compose(api, *members, to={"format": "quaternion"})
    product = ScipyRotation.identity(3)
    for i in range(200):
        product = (batch if i == 100 else singles[i]) * product
    got = ScipyRotation.from_quat(np.array(reply["rotation"]["quaternion"]), scalar_first=True)
    assert (got * product.inv()).magnitude().max() < 1e-13
    assert [(w["code"], w["index"]) for w in reply["warnings"]] == [("normalized", None)]
    assert reply["warnings"][0]["message"].startswith("The rotations[150] was normalized")
    members[151] = {"format": "quaternion", "quaternion": [0, 0, 0, 0]}
    assert_problem(api.post("/v1/compose", {"rotations": members}), 422, ["body", "rotations", 151, "quaternion"])
