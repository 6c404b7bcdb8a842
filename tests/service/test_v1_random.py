"""POST /v1/random: uniform random rotations in every format, reproducible by seed, inline and in the pool."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from scipy import stats

import core
from service import pipeline
from service.models import MAX_DRAWN_SEED
from service.pipeline import INLINE_ITEMS, OPERATIONS
from service.settings import Settings
from v1_helpers import (
    BATCH_TOO_LARGE,
    SPECS_2D,
    SPECS_3D,
    VALIDATION_ERROR,
    Api,
    api,
    assert_close,
    assert_problem,
    assert_same_planar,
    assert_same_rotations,
    assert_states_conventions,
    planar_angles,
    small_batch_api,
    spec_id,
    spec_of,
    to_scipy,
)

#: Samples of the distribution tests: past INLINE_ITEMS, so a pool process draws them.
SAMPLES = 100_000
P_MIN = 0.01


def draw(api: Api, **body: Any) -> dict[str, Any]:
    return api.ok("/v1/random", body)


# The reply's shape


def test_one_rotation_by_default(api: Api) -> None:
    body = draw(api)
    assert set(body) == {"rotation", "warnings", "seed"} and body["warnings"] == []
    assert_states_conventions(body["rotation"], {"format": "quaternion"})
    q = body["rotation"]["quaternion"]
    assert len(q) == 4 and all(isinstance(c, float) for c in q)
    assert abs(np.linalg.norm(q) - 1) < 1e-15 and q[0] >= 0


@pytest.mark.parametrize("count", [1, 5])
def test_a_count_gives_a_batch_even_of_one(api: Api, count: int) -> None:
    q = draw(api, count=count, seed=1)["rotation"]["quaternion"]
    assert np.shape(q) == (count, 4)


def test_nulls_are_absent_fields(api: Api) -> None:
    body = draw(api, count=None, seed=None, dimension=None, to=None)
    assert np.shape(body["rotation"]["quaternion"]) == (4,) and isinstance(body["seed"], int)


# Reproducibility


def test_a_seed_gives_the_same_reply(api: Api) -> None:
    first = api.post("/v1/random", {"count": 20, "seed": 7}).content
    assert api.post("/v1/random", {"count": 20, "seed": 7}).content == first
    body = json.loads(first)
    assert body["seed"] == 7
    np.testing.assert_array_equal(body["rotation"]["quaternion"], core.canonical(core.random(20, 3, seed=7)))


def test_an_unseeded_call_returns_its_seed_and_can_be_repeated(api: Api) -> None:
    first = draw(api, count=3, to={"format": "euler", "sequence": "ZYX", "frame": "intrinsic"})
    seed = first["seed"]
    assert isinstance(seed, int) and 0 <= seed <= MAX_DRAWN_SEED  # exact as a double, so in any JSON client
    again = draw(api, count=3, seed=seed, to={"format": "euler", "sequence": "ZYX", "frame": "intrinsic"})
    assert again == first
    assert draw(api, count=3)["seed"] != seed  # fresh entropy each call (equal with probability 2**-53)


def test_different_seeds_give_different_rotations(api: Api) -> None:
    replies = [draw(api, count=4, seed=seed)["rotation"]["quaternion"] for seed in (0, 1, core.MAX_SEED)]
    assert replies[0] != replies[1] and replies[0] != replies[2] and replies[1] != replies[2]


def no_work(*args: Any, **kwargs: Any) -> np.ndarray:
    raise AssertionError("drew rotations in the event loop's process")


@pytest.mark.parametrize("dimension", [2, 3])
def test_a_pool_process_draws_what_the_event_loop_draws(
    api: Api, monkeypatch: pytest.MonkeyPatch, dimension: int
) -> None:
    """A count past INLINE_ITEMS runs in a pool process (spawned: another interpreter); the same seed gives
    the same reply there, byte for byte, and its first rotations are those of a small count drawn inline."""
    request = {"count": 2 * INLINE_ITEMS, "seed": 99, "dimension": dimension}
    with monkeypatch.context() as patch:
        patch.setattr(core, "random", no_work)  # in this process only, so the reply is the pool's
        from_pool = api.post("/v1/random", request)
    assert from_pool.status_code == 200, from_pool.text
    settings = Settings()
    op = OPERATIONS["/v1/random"]
    inline = pipeline.run(op, pipeline.parse(op, json.dumps(request).encode(), settings), settings)
    assert from_pool.content == inline.body
    field = "quaternion" if dimension == 3 else "complex"
    small = draw(api, count=10, seed=99, dimension=dimension)["rotation"][field]
    np.testing.assert_allclose(small, from_pool.json()["rotation"][field][:10], rtol=0, atol=1e-15)


# Every format


@pytest.mark.parametrize("target", SPECS_3D, ids=spec_id)
def test_every_3d_format(api: Api, target: dict[str, str]) -> None:
    body = draw(api, count=6, seed=3, to=target)
    assert_states_conventions(body["rotation"], target)
    reference = draw(api, count=6, seed=3)["rotation"]
    assert_same_rotations(body["rotation"], reference, atol=1e-12)


@pytest.mark.parametrize("target", SPECS_2D, ids=spec_id)
def test_every_2d_format_and_its_dimension_is_the_default(api: Api, target: dict[str, str]) -> None:
    body = draw(api, count=6, seed=3, to=target)
    assert_states_conventions(body["rotation"], target)
    reference = draw(api, count=6, seed=3, dimension=2)["rotation"]
    assert reference["format"] == "complex_2d"
    assert_same_planar(body["rotation"], reference)
    assert draw(api, count=6, seed=3, dimension=2, to=target) == body


@pytest.mark.parametrize("target", SPECS_3D, ids=spec_id)
def test_a_3d_target_with_dimension_2_gives_turns_about_z(api: Api, target: dict[str, str]) -> None:
    body = draw(api, count=6, seed=4, dimension=2, to=target)
    assert_states_conventions(body["rotation"], target)
    angles = planar_angles(draw(api, count=6, seed=4, dimension=2)["rotation"])
    expected = {"format": "rotation_vector", "rotation_vector": np.c_[np.zeros((6, 2)), angles].tolist()}
    assert_same_rotations(body["rotation"], expected, atol=1e-12)
    tilt = core.tilt_of_quaternion(to_scipy(body["rotation"]).as_quat(scalar_first=True))
    assert tilt.max() < 1e-7


@pytest.mark.parametrize("target", SPECS_2D, ids=spec_id)
def test_a_2d_target_with_dimension_3_is_refused(api: Api, target: dict[str, str]) -> None:
    response = api.post("/v1/random", {"dimension": 3, "to": target})
    body = assert_problem(response, 422, ["body", "to", "format"], problem_type=VALIDATION_ERROR)
    assert body["errors"][0]["message"].startswith("Expected a 3D format for dimension 3 ('quaternion', ")
    assert f"got {target['format']!r} (2D)" in body["detail"] and "send dimension 2 or none" in body["detail"]


# Limits and types


def test_count_is_checked_against_max_batch_before_any_work(
    small_batch_api: Api, api: Api, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert np.shape(small_batch_api.ok("/v1/random", {"count": 3})["rotation"]["quaternion"]) == (3, 4)
    body = assert_problem(small_batch_api.post("/v1/random", {"count": 4}), 413, ["body", "count"])
    assert body["type"] == BATCH_TOO_LARGE and body["detail"] == "Expected at most 3 items (MAX_BATCH), got 4"

    monkeypatch.setattr(core, "random", no_work)
    for count in (1_000_001, 10**18):
        assert_problem(api.post("/v1/random", {"count": count}), 413, ["body", "count"], problem_type=BATCH_TOO_LARGE)


@pytest.mark.parametrize(
    ("body", "loc", "message"),
    [
        ({"count": 0}, ["body", "count"], "Expected a number >= 1, got 0"),
        ({"count": -3}, ["body", "count"], "Expected a number >= 1, got -3"),
        ({"count": True}, ["body", "count"], "Expected an integer, got true"),
        ({"count": "5"}, ["body", "count"], "Expected an integer, got '5'"),
        ({"count": 2.0}, ["body", "count"], "Expected an integer, got 2.0"),
        ({"count": [2]}, ["body", "count"], "Expected an integer, got [2]"),
        ({"seed": -1}, ["body", "seed"], "Expected a number >= 0, got -1"),
        ({"seed": 2**63}, ["body", "seed"], f"Expected a number <= {2**63 - 1}, got {2**63}"),
        ({"seed": False}, ["body", "seed"], "Expected an integer, got false"),
        ({"seed": "42"}, ["body", "seed"], "Expected an integer, got '42'"),
        ({"dimension": 4}, ["body", "dimension"], "Expected a number <= 3, got 4"),
        ({"dimension": 1}, ["body", "dimension"], "Expected a number >= 2, got 1"),
        ({"dimension": "3"}, ["body", "dimension"], "Expected an integer, got '3'"),
        ({"to": {"format": "euler"}}, ["body", "to", "sequence"], "Expected the field `sequence`, got none"),
        ({"counts": 2}, ["body", "counts"], "Expected no field `counts`, got 2"),
    ],
    ids=lambda v: json.dumps(v) if isinstance(v, dict) else None,
)
def test_bad_fields_are_422_naming_the_field(api: Api, body: dict[str, Any], loc: list[Any], message: str) -> None:
    problem = assert_problem(api.post("/v1/random", body), 422, loc, problem_type=VALIDATION_ERROR)
    assert problem["errors"][0]["message"] == message


# The distribution, through the API: a pool process draws, the reply's encoding must not bias it


def angle_cdf(t: np.ndarray) -> np.ndarray:
    """CDF of a uniform rotation's angle, of density (1 - cos t) / pi on [0, pi]."""
    return (t - np.sin(t)) / np.pi


def test_3d_replies_are_uniform_on_so3(api: Api) -> None:
    rotation = draw(api, count=SAMPLES, seed=2024, to={"format": "axis_angle"})["rotation"]
    angle, axis = np.asarray(rotation["angle"]), np.asarray(rotation["axis"])
    p = {"angle": stats.kstest(angle, angle_cdf).pvalue}
    p.update({f"axis {'xyz'[k]}": stats.kstest(axis[:, k], stats.uniform(-1, 2).cdf).pvalue for k in range(3)})
    assert min(p.values()) > P_MIN, p


def test_2d_replies_are_uniform_on_the_circle(api: Api) -> None:
    angle = np.asarray(draw(api, count=SAMPLES, seed=2024, to={"format": "angle_2d"})["rotation"]["angle"])
    assert np.all((angle > -np.pi) & (angle <= np.pi))
    assert stats.kstest(angle, stats.uniform(-np.pi, 2 * np.pi).cdf).pvalue > P_MIN


def test_the_reply_states_every_convention(api: Api) -> None:
    target = {"format": "matrix", "convention": "row_vectors"}
    rotation = draw(api, seed=0, to=target)["rotation"]
    assert_close({k: rotation[k] for k in spec_of(target)}, spec_of(target))
    m = np.asarray(rotation["matrix"])
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(m) == pytest.approx(1, abs=1e-15)
