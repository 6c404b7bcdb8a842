"""POST /v1/interpolate: every method through the API, the talk's examples, and its refusals."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

from service.app import create_app
from service.settings import Settings
from tests.service.infra_support import PortalClient, asgi_client

METHODS = ["slerp", "nlerp", "nlerp_blow", "lerp", "squad", "spline", "bezier"]


@pytest.fixture
def client() -> Iterator[PortalClient]:
    with asgi_client(create_app(Settings(max_batch=1000))) as c:
        yield c


def euler(angles: list[float]) -> dict[str, Any]:
    return {"format": "euler", "angles": angles, "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}


def quaternion(q: Any) -> dict[str, Any]:
    return {"format": "quaternion", "quaternion": list(map(float, q))}


def interpolate(client: PortalClient, body: dict[str, Any], status: int = 200) -> dict[str, Any]:
    response = client.post("/v1/interpolate", json=body)
    assert response.status_code == status, response.text
    return response.json()


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle between rows of unit (w, x, y, z) quaternions, up to sign (accurate near 0, unlike acos)."""
    b = b * np.where(np.sum(a * b, axis=1) < 0, -1.0, 1.0)[:, None]
    return 4 * np.arctan2(np.linalg.norm(a - b, axis=1), np.linalg.norm(a + b, axis=1))


def random_keys(count: int, seed: int) -> np.ndarray:
    return Rotation.random(count, rng=seed).as_quat(scalar_first=True)


def test_slerp_matches_scipy(client: PortalClient) -> None:
    keys = random_keys(5, 0)
    times = [0.0, 0.5, 2.0, 2.5, 4.0]
    sample_times = np.linspace(0, 4, 41)
    body = interpolate(
        client,
        {
            "keyframes": [{"time": t, "rotation": quaternion(q)} for t, q in zip(times, keys, strict=True)],
            "method": "slerp",
            "times": sample_times.tolist(),
        },
    )
    ours = np.array(body["rotations"]["quaternion"])
    theirs = Slerp(times, Rotation.from_quat(keys, scalar_first=True))(sample_times).as_quat(scalar_first=True)
    assert angle_between(ours, theirs).max() < 1e-12
    assert body["times"] == pytest.approx(sample_times.tolist())
    assert body["method"] == "slerp" and body["path"] == "shortest"
    assert body["rotations"]["order"] == "wxyz"


def test_spline_matches_scipy(client: PortalClient) -> None:
    keys = random_keys(6, 1)
    times = [0.0, 1.0, 1.5, 3.0, 3.2, 5.0]
    body = interpolate(
        client,
        {
            "keyframes": [{"time": t, "rotation": quaternion(q)} for t, q in zip(times, keys, strict=True)],
            "method": "spline",
            "samples": 51,
        },
    )
    ours = np.array(body["rotations"]["quaternion"])
    spline = RotationSpline(times, Rotation.from_quat(keys, scalar_first=True))
    theirs = spline(np.linspace(0, 5, 51)).as_quat(scalar_first=True)
    assert angle_between(ours, theirs).max() < 1e-9


@pytest.mark.parametrize("method", METHODS)
def test_every_method_passes_through_its_keys_and_returns_unit_rotations(client: PortalClient, method: str) -> None:
    keys = random_keys(4, 2)
    times = [0.0, 1.0, 2.0, 3.0]
    body = interpolate(
        client,
        {
            "keyframes": [{"time": t, "rotation": quaternion(q)} for t, q in zip(times, keys, strict=True)],
            "method": method,
            "times": times,
        },
    )
    got = np.array(body["rotations"]["quaternion"])
    assert np.linalg.norm(got, axis=1) == pytest.approx(1, abs=1e-12)
    through = [0, 3] if method == "bezier" else [0, 1, 2, 3]
    assert angle_between(got[through], keys[through]).max() < 1e-9


@pytest.mark.parametrize("method", ["slerp", "nlerp", "nlerp_blow", "squad", "spline"])
def test_path_direct_keeps_signs_and_shortest_flips(client: PortalClient, method: str) -> None:
    # 170 degrees about z then a key given with its negative sign: shortest and direct differ in the middle
    a = [1.0, 0.0, 0.0, 0.0]
    b = [-np.cos(np.radians(85)), 0.0, 0.0, -np.sin(np.radians(85))]
    body = {"start": quaternion(a), "end": quaternion(b), "method": method, "times": [0.5]}
    shortest = np.array(interpolate(client, {**body, "path": "shortest"})["rotations"]["quaternion"])
    direct = np.array(interpolate(client, {**body, "path": "direct"})["rotations"]["quaternion"])
    half_turn = angle_between(shortest, np.array([[np.cos(np.radians(42.5)), 0, 0, np.sin(np.radians(42.5))]]))
    assert half_turn.max() < 1e-3  # the short way: 85 degrees at t = 0.5
    assert angle_between(shortest, direct).max() > 1.0  # the long way round is elsewhere


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("path", ["shortest", "direct"])
def test_spinor_keyframes_follow_their_signs_as_quaternions_about_z_do(
    client: PortalClient, method: str, path: str
) -> None:
    # A spinor (cos h, sin h) and the quaternion (cos h, 0, 0, sin h) are the same numbers: each method and path
    # gives the same rotations from either. `direct` had been dropped for spinors (but by lerp): their signs were
    # lost in the unit complex numbers they decode to. The second segment's spinors have a negative dot product:
    # half-angles 80 to 190 degrees (direct) or to 10 (shortest, flipped).
    halves = np.radians([0.0, 80.0, 10.0, 20.0])
    signs = np.array([1.0, 1.0, -1.0, -1.0])
    spinors = (np.stack([np.cos(halves), np.sin(halves)], axis=1) * signs[:, None]).tolist()
    times = [0.0, 1.0, 2.0, 3.0]
    samples = np.linspace(0.0, 3.0, 13).tolist()

    def keyframes(rotation: Any) -> list[dict[str, Any]]:
        return [{"time": t, "rotation": rotation(k)} for t, k in zip(times, spinors, strict=True)]

    planar = interpolate(
        client,
        {
            "keyframes": keyframes(lambda k: {"format": "spinor_2d", "spinor": k}),
            "times": samples,
            "method": method,
            "path": path,
            "to": {"format": "complex_2d"},
        },
    )["rotations"]["complex"]
    spatial = interpolate(
        client,
        {
            "keyframes": keyframes(lambda k: quaternion([k[0], 0.0, 0.0, k[1]])),
            "times": samples,
            "method": "slerp" if method == "lerp" else method,  # lerp of quaternions is not that of spinors
            "path": path,
            "to": {"format": "quaternion"},
        },
    )["rotations"]["quaternion"]
    angles = np.angle(np.array(planar) @ [1, 1j])
    w, z = np.array(spatial)[:, 0], np.array(spatial)[:, 3]
    expected = 2 * np.arctan2(z, w)
    # The spinors' own lerp, and 2D nlerp on the shortest path (on full-angle complex numbers, as the talk does),
    # are other curves: they meet slerp's at the keyframes.
    other = method == "lerp" or (path == "shortest" and method.startswith("nlerp"))
    at = slice(None, None, 4) if other else slice(None)
    assert np.abs(np.angle(np.exp(1j * (angles[at] - expected[at])))).max() < 1e-12, (method, path)
    if path == "direct" and method == "slerp":  # the long way in the second segment: 160 + 220 degrees
        assert abs(np.degrees(angles[6]) + 90.0) < 1e-9  # at t = 1.5, 160 + 110; the short way is at 160 - 70


def test_opposite_spinor_keyframes_are_refused_with_path_direct(client: PortalClient) -> None:
    body = {"start": {"format": "spinor_2d", "spinor": [1, 0]}, "end": {"format": "spinor_2d", "spinor": [-1, 0]}}
    problem = interpolate(client, {**body, "samples": 3, "path": "direct"}, status=422)
    assert problem["errors"][0]["loc"] == ["body", "end"]
    assert "not opposite with path='direct'" in problem["detail"]
    shortest = interpolate(client, {**body, "samples": 3, "to": {"format": "angle_2d", "unit": "deg"}})
    assert shortest["rotations"]["angle"] == [0.0, 0.0, 0.0]  # s and -s: the same rotation, no turn at all


def test_talk_euler_lerp_midpoint(client: PortalClient) -> None:
    body = interpolate(client, {"start": euler([0, 90, 0]), "end": euler([90, 45, 90]), "method": "lerp", "samples": 3})
    assert body["rotations"]["angles"][1] == pytest.approx([45, 67.5, 45])
    assert body["rotations"]["sequence"] == "ZYX" and body["rotations"]["unit"] == "deg"


def test_talk_true_midpoint_is_slerp(client: PortalClient) -> None:
    body = interpolate(client, {"start": euler([0, 90, 0]), "end": euler([90, 45, 90]), "samples": 3})
    assert body["rotations"]["angles"][1] == pytest.approx([90, 67.5, 90])
    start = Rotation.from_euler("ZYX", [0, 90, 0], degrees=True)
    end = Rotation.from_euler("ZYX", [90, 45, 90], degrees=True)
    middle = Rotation.from_euler("ZYX", body["rotations"]["angles"][1], degrees=True)
    assert (start.inv() * end).magnitude() == pytest.approx(np.radians(45))
    assert (start.inv() * middle).magnitude() == pytest.approx(np.radians(22.5))
    assert (middle.inv() * end).magnitude() == pytest.approx(np.radians(22.5))


def test_talk_angle_lerp_does_not_spin(client: PortalClient) -> None:
    body = interpolate(
        client,
        {
            "start": {"format": "angle_2d", "angle": 30, "unit": "deg"},
            "end": {"format": "angle_2d", "angle": 390, "unit": "deg"},
            "method": "lerp",
            "samples": 5,
        },
    )
    assert body["rotations"]["angle"] == pytest.approx([30] * 5)


def test_talk_matrix_lerp_through_zero_is_a_422_naming_the_time(client: PortalClient) -> None:
    minus = {"format": "matrix_2d", "matrix": [[0, 1], [-1, 0]]}
    plus = {"format": "matrix_2d", "matrix": [[0, -1], [1, 0]]}
    problem = interpolate(client, {"start": minus, "end": plus, "method": "lerp", "samples": 3}, status=422)
    assert "t = 0.5" in problem["detail"]
    assert problem["errors"][0]["loc"][:2] == ["body", "samples"]


def test_nlerp_2d_half_turn_is_a_422(client: PortalClient) -> None:
    problem = interpolate(
        client,
        {
            "start": {"format": "angle_2d", "angle": 0, "unit": "deg"},
            "end": {"format": "angle_2d", "angle": 180, "unit": "deg"},
            "method": "nlerp",
            "samples": 3,
        },
        status=422,
    )
    assert problem["detail"].startswith("Expected")


def test_to_defaults_to_first_keyframe_and_can_be_given(client: PortalClient) -> None:
    body = {
        "keyframes": [
            {"time": 0, "rotation": euler([0, 0, 0])},
            {"time": 2, "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 1}},
        ],
        "samples": 3,
    }
    assert interpolate(client, body)["rotations"]["format"] == "euler"
    converted = interpolate(client, {**body, "to": {"format": "axis_angle", "unit": "rad"}})["rotations"]
    assert converted["angle"] == pytest.approx([0, 0.5, 1.0])
    assert interpolate(client, body)["times"] == [0, 1, 2]


@pytest.mark.parametrize(
    "body, status, fragment",
    [
        ({"start": euler([0, 0, 0]), "end": euler([10, 0, 0])}, 422, "exactly one of `samples` and `times`"),
        ({"start": euler([0, 0, 0]), "end": euler([10, 0, 0]), "samples": 3, "times": [0]}, 422, "got both"),
        ({"start": euler([0, 0, 0]), "samples": 3}, 422, "`start` without `end`"),
        ({"start": euler([0, 0, 0]), "end": euler([10, 0, 0]), "samples": 1}, 422, "Expected a number >= 2, got 1"),
        ({"start": euler([0, 0, 0]), "end": euler([10, 0, 0]), "times": [0.5, 1.5]}, 422, "[0, 1]"),
        (
            {
                "keyframes": [{"time": 1, "rotation": euler([0, 0, 0])}, {"time": 1, "rotation": euler([1, 0, 0])}],
                "samples": 3,
            },
            422,
            "strictly increasing",
        ),
        ({"start": euler([0, 0, 0]), "end": {"format": "angle_2d", "angle": 1}, "samples": 3}, 422, "dimension"),
        (
            {
                "start": euler([0, 0, 0]),
                "end": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 1},
                "samples": 3,
                "method": "lerp",
            },
            422,
            "format and conventions for lerp",
        ),
        (
            {
                "start": {"format": "quaternion", "quaternion": [[1, 0, 0, 0], [1, 0, 0, 0]]},
                "end": euler([10, 0, 0]),
                "samples": 3,
            },
            422,
            "one rotation per keyframe",
        ),
        ({"start": euler([0, 0, 0]), "end": euler([10, 0, 0]), "samples": 1001}, 413, "MAX_BATCH"),
        ({"start": euler([0, 0, 0]), "end": euler([10, 0, 0]), "method": "cubic", "samples": 3}, 422, "slerp"),
        (
            {
                "keyframes": [{"time": t, "rotation": euler([t, 0, 0])} for t in range(40)],
                "method": "bezier",
                "samples": 1000,
            },
            413,
            "bezier",
        ),
    ],
)
def test_refusals(client: PortalClient, body: dict[str, Any], status: int, fragment: str) -> None:
    problem = interpolate(client, body, status=status)
    assert fragment in problem["detail"] or any(fragment in e["message"] for e in problem.get("errors", []))
    assert problem["status"] == status and problem["errors"]


def test_a_sample_with_no_2d_form_is_named_in_the_message_at_the_target(client: PortalClient) -> None:
    # The samples are results: no place in the request holds sample 1, so the problem is at `to`, which cannot
    # hold it, and the message says which sample (it had been located at `to[1]`, a key `to` does not have).
    body = {
        "start": quaternion([1, 0, 0, 0]),
        "end": {"format": "axis_angle", "axis": [1, 0, 0], "angle": 1},
        "samples": 3,
        "to": {"format": "angle_2d"},
    }
    problem = interpolate(client, body, status=422)
    assert problem["errors"] == [{"loc": ["body", "to"], "message": problem["detail"]}]
    assert problem["detail"] == (
        "Expected a rotation about the z axis to convert to 2D (tilt <= 1e-06 rad), got tilt = 0.5 rad at sample 1"
    )


def test_bezier_counts_its_slerps_as_work() -> None:
    # 64 keyframes and 9,920 samples: a 10 KB body, 20M slerps, 2.65 s of work. Counted as its samples (9,984
    # items) it had been admitted beside seven more like it, which waited 21 s in the pool; at ten slerps an item
    # (about what a converted rotation costs) it takes the pool's whole budget, and the others get 503 at once.
    import orjson

    from service.pipeline import INLINE_ITEMS, OPERATIONS, parse
    from service.routes.v1 import SLERPS_PER_ITEM

    keyframes = [
        {"time": i, "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": i / 10}} for i in range(64)
    ]
    op = OPERATIONS["/v1/interpolate"]

    def work(method: str, samples: int) -> int:
        parsed = parse(op, orjson.dumps({"keyframes": keyframes, "samples": samples, "method": method}), Settings())
        assert not hasattr(parsed, "status"), parsed
        return parsed.work  # type: ignore[union-attr]

    assert work("slerp", 9920) == 64 + 9920
    assert work("bezier", 9920) == 64 + 9920 + 9920 * 64 * 63 // 2 // SLERPS_PER_ITEM
    assert work("bezier", 9920) * 32 >= Settings().pool_budget_mib * 2**20 * 0.95
    assert work("bezier", 30) > INLINE_ITEMS  # 60,000 slerps: not on the event loop
