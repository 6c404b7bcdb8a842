"""Regression tests for bugs the reliability gates found, each asserting the correct behaviour.

Each test names the gate that found it. They fail until service/ or core/ is fixed; none is marked xfail,
so a fix shows up as a pass. The server-level ones (slow clients, memory) live in test_faults.py.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from typing import Any

import pytest

from reliability_support import load_openapi, operations
from service.app import create_app
from service.settings import Settings

from ._client import InProcessClient

# numpy's overflow warnings would become exceptions (filterwarnings = error) and so 500s that production,
# where warnings are only logged, does not answer: ignore exactly those, to see what a client sees.
pytestmark = [
    pytest.mark.reliability,
    pytest.mark.filterwarnings(
        "ignore:overflow encountered:RuntimeWarning",
        "ignore:invalid value encountered:RuntimeWarning",
        "ignore:divide by zero encountered:RuntimeWarning",
    ),
]

PROBLEM = "application/problem+json"
HUGE = 1.7e308
Q = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}


@pytest.fixture(scope="module")
def client() -> Iterator[InProcessClient]:
    api = InProcessClient(create_app(Settings()))
    yield api
    api.close()


def _numbers(node: Any) -> Iterator[Any]:
    if isinstance(node, dict):
        for value in node.values():
            yield from _numbers(value)
    elif isinstance(node, list):
        for value in node:
            yield from _numbers(value)
    else:
        yield node


def _value_fields(rotation: dict[str, Any]) -> list[Any]:
    return [v for k, v in rotation.items() if isinstance(v, (list, int, float)) and not isinstance(v, bool)]


def assert_finite_rotation_or_422(client: InProcessClient, path: str, body: dict[str, Any]) -> dict[str, Any] | None:
    """A 422 problem naming a field, or a 200 whose numbers are all finite and whose rotation is valid input."""
    response = client.post_json(path, body)
    assert response.status_code in (200, 422), (
        f"{path} {json.dumps(body)[:200]} -> {response.status_code} {response.text[:300]}"
    )
    if response.status_code == 422:
        problem = response.json()
        assert response.headers["content-type"] == PROBLEM
        assert problem["errors"] and problem["errors"][0]["loc"][0] == "body"
        return None
    result = response.json()
    values = [
        v for part in (_value_fields(result["rotation"]) if "rotation" in result else [result]) for v in _numbers(part)
    ]
    bad = [v for v in values if v is None or (isinstance(v, float) and not math.isfinite(v))]
    assert not bad, f"{path} {json.dumps(body)[:200]} answered 200 with non-finite numbers: {response.text[:300]}"
    if "rotation" in result:
        # Every output rotation is valid as a request rotation (issue 3): send it back.
        echo = client.post_json("/v1/convert", {"rotation": result["rotation"], "to": {"format": "quaternion"}})
        assert echo.status_code == 200, (
            f"{path} {json.dumps(body)[:200]} answered a rotation that is no rotation: "
            f"{response.text[:300]} -> {echo.text[:300]}"
        )
    return result


# Gate 1 (schemathesis, status_code_conformance): 400 and 415 are answered but not documented.


@pytest.mark.parametrize(
    "operation", [op for op in operations(load_openapi()) if op.body_schema is not None], ids=lambda op: op.label
)
@pytest.mark.parametrize("status", ["400", "415"])
def test_openapi_documents_malformed_json_and_media_type_problems(operation: Any, status: str) -> None:
    """Found by schemathesis: ``curl -X POST -H 'Content-Type: application/json' -d $'\\x00' /v1/convert``
    answers 400 (and a text/plain body 415), neither of which the committed openapi.json lists."""
    document = load_openapi()
    responses = document["paths"][operation.path][operation.method.lower()]["responses"]
    assert status in responses, f"{operation.label} documents {sorted(responses)}, not {status}"
    assert PROBLEM in responses[status].get("content", {})


# Gate 1 (schemathesis, not_a_server_error): a non-list `vectors`, `source` or `target` is a 500.


@pytest.mark.parametrize("value", [None, False, 0, 1.5, "abc"], ids=["null", "false", "zero", "float", "string"])
@pytest.mark.parametrize(
    "path, name", [("/v1/apply", "vectors"), ("/v1/from-vectors", "source"), ("/v1/from-vectors", "target")]
)
def test_non_list_vectors_are_a_422(client: InProcessClient, path: str, name: str, value: Any) -> None:
    """``{"rotation": Q, "vectors": null}`` raised TypeError in the ``Vectors`` discriminator (len(None))."""
    body = {"rotation": Q, "vectors": [1, 0, 0]} if path == "/v1/apply" else {"source": [1, 0, 0], "target": [0, 1, 0]}
    body[name] = value
    response = client.post_json(path, body)
    assert response.status_code == 422, response.text[:300]
    assert response.headers["content-type"] == PROBLEM
    assert any(error["loc"][:2] == ["body", name] for error in response.json()["errors"])


# Gate 1 (schemathesis, response_schema_conformance) and the corpus probes: overflow gives `null` in a 200.

OVERFLOW_CASES = {
    "convert-mrp-1e200": (
        "/v1/convert",
        {"rotation": {"format": "mrp", "mrp": [1e200, 0, 0]}, "to": {"format": "quaternion"}},
    ),
    "inverse-mrp-huge": ("/v1/inverse", {"rotation": {"format": "mrp", "mrp": [HUGE, 0, 0]}}),
    "compose-mrp-huge": ("/v1/compose", {"rotations": [{"format": "mrp", "mrp": [HUGE, 0, 0]}, Q]}),
    "distance-mrp-huge": ("/v1/distance", {"a": {"format": "mrp", "mrp": [HUGE, 0, 0]}, "b": Q}),
    "convert-rotation-vector-1e300": (
        "/v1/convert",
        {"rotation": {"format": "rotation_vector", "rotation_vector": [1e300, 0, 0]}, "to": {"format": "quaternion"}},
    ),
    "compose-rotation-vector-huge": (
        "/v1/compose",
        {"rotations": [{"format": "rotation_vector", "rotation_vector": [0, 0, -HUGE]}]},
    ),
    "from-vectors-huge-3d": ("/v1/from-vectors", {"source": [HUGE, HUGE, 0], "target": [0, 1, 0]}),
    "from-vectors-huge-2d": ("/v1/from-vectors", {"source": [HUGE, HUGE], "target": [0, 1]}),
    "apply-huge-vector-3d": (
        "/v1/apply",
        {
            "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 45, "unit": "deg"},
            "vectors": [HUGE, HUGE, 0],
        },
    ),
    "apply-huge-vector-2d": (
        "/v1/apply",
        {"rotation": {"format": "angle_2d", "angle": 45, "unit": "deg"}, "vectors": [HUGE, HUGE]},
    ),
    # normalize: true divides by a norm that overflowed to infinity.
    "normalize-quaternion-huge": (
        "/v1/convert",
        {
            "rotation": {"format": "quaternion", "quaternion": [HUGE, HUGE, 0, 0], "normalize": True},
            "to": {"format": "matrix"},
        },
    ),
    "normalize-axis-huge": (
        "/v1/convert",
        {
            "rotation": {"format": "axis_angle", "axis": [HUGE, HUGE, 0], "angle": 1, "normalize": True},
            "to": {"format": "quaternion"},
        },
    ),
}


@pytest.mark.parametrize("path, body", list(OVERFLOW_CASES.values()), ids=list(OVERFLOW_CASES))
def test_extreme_finite_values_give_finite_rotations_or_422(
    client: InProcessClient, path: str, body: dict[str, Any]
) -> None:
    """Finite inputs near the float limit overflow inside the core (|p|^2, |v|^2, M v) and come back as
    `null` in a 200, or as a "normalized" non-rotation. Expected: finite valid output, or a 422."""
    assert_finite_rotation_or_422(client, path, body)


@pytest.mark.parametrize(
    "rotation, to, field, expected",
    [
        (
            {"format": "quaternion", "quaternion": [HUGE, HUGE, 0, 0], "normalize": True},
            {"format": "quaternion"},
            "quaternion",
            [math.sqrt(0.5), math.sqrt(0.5), 0, 0],
        ),
        (
            {"format": "complex_2d", "complex": [HUGE, HUGE], "normalize": True},
            {"format": "angle_2d", "unit": "deg"},
            "angle",
            45.0,
        ),
    ],
    ids=["quaternion", "complex_2d"],
)
def test_normalize_of_huge_values_keeps_the_direction(
    client: InProcessClient, rotation: dict[str, Any], to: dict[str, Any], field: str, expected: Any
) -> None:
    """``normalize: true`` on the quaternion [1.7e308, 1.7e308, 0, 0] answered the zero matrix (to a
    quaternion: not unit); on the complex [1.7e308, 1.7e308] the angle 0 instead of 45 degrees. The direction
    is well defined: keep it (scale by the largest component before the norm), or answer 422."""
    response = client.post_json("/v1/convert", {"rotation": rotation, "to": to})
    assert response.status_code in (200, 422), response.text[:300]
    if response.status_code == 200:
        assert response.json()["rotation"][field] == pytest.approx(expected)


@pytest.mark.parametrize("mrp", [[HUGE, 0, 0], [2.474156160712488e205, -4.636794879904751e16, -8.329697641558837e247]])
def test_mean_of_extreme_mrp_is_not_a_500(client: InProcessClient, mrp: list[float]) -> None:
    """``POST /v1/mean {"rotation": {"format": "mrp", "mrp": [[1.7e308, 0, 0], [0, 1, 0]]}}`` raised
    numpy.linalg.LinAlgError("Eigenvalues did not converge") from the NaN matrix: a 500."""
    assert_finite_rotation_or_422(client, "/v1/mean", {"rotation": {"format": "mrp", "mrp": [mrp, [0, 1, 0]]}})


# Bad-input corpus probes: `normalize` is lax where every number is strict.


@pytest.mark.parametrize("value", ["yes", "true", 1, 0, "off"])
def test_normalize_must_be_a_json_boolean(client: InProcessClient, value: Any) -> None:
    """``"normalize": "yes"`` (or 1) is accepted as true: pydantic's lax bool. Numbers refuse strings and
    booleans (strict), so a boolean should refuse strings and numbers too: 422 at the field."""
    response = client.post_json("/v1/convert", {"rotation": {**Q, "normalize": value}, "to": {"format": "matrix"}})
    assert response.status_code == 422, response.text[:300]
    assert any("normalize" in error["loc"] for error in response.json()["errors"])


# Gate 1, long form (schemathesis, 2,000 examples): nearly antiparallel vectors with a denormal tilt.


@pytest.mark.parametrize("tilt", [1e-150, 1e-160, 1e-170, 1e-200, 1e-300, 5e-324])
def test_nearly_antiparallel_vectors_give_a_unit_half_turn(client: InProcessClient, tilt: float) -> None:
    """Found as a 500 (divide by zero in core.from_two_vectors) for ``{"source": [[0.0, 0.5, 3.18e161]],
    "target": [0, 0, -1]}``. In production the same input answers 422 "got an overflow" for a tilt of 1e-170,
    and for 1e-160 a 200 with the quaternion [5e-161, -1.0000055664551362, 0, 0], which is not unit (|q| - 1
    = 5.6e-6, above the 1e-6 tolerance). The vectors are valid: expected a unit half turn about an axis in the xy
    plane."""
    response = client.post_json("/v1/from-vectors", {"source": [0.0, tilt, 1.0], "target": [0.0, 0.0, -1.0]})
    assert response.status_code == 200, response.text[:300]
    w, x, y, z = response.json()["rotation"]["quaternion"]
    assert math.sqrt(w * w + x * x + y * y + z * z) == pytest.approx(1.0, abs=1e-12)
    # A half turn about any axis in the xy plane takes +z onto -z (within the tilt): w = 0 and z = 0.
    assert [abs(w), abs(z)] == pytest.approx([0.0, 0.0], abs=1e-12)


def test_mean_of_a_rotation_vector_whose_norm_overflows_is_not_a_500(client: InProcessClient) -> None:
    """Found by the long schemathesis run: ``POST /v1/mean {"rotation": {"format": "rotation_vector",
    "rotation_vector": [0.0, 3.280811678258314e+300, 1.7976931348623155e+308]}}`` raises
    numpy.linalg.LinAlgError("Eigenvalues did not converge"), a 500; /v1/convert and /v1/inverse answer the
    same rotation with 422 "Expected values whose result fits a 64-bit float, got an overflow"."""
    rotation = {"format": "rotation_vector", "rotation_vector": [0.0, 3.280811678258314e300, 1.7976931348623155e308]}
    assert_finite_rotation_or_422(client, "/v1/mean", {"rotation": rotation})
