"""Every 422 message reads "Expected ..., got ...", pydantic's own included.

A corpus names one bad body for each error type that the request models
raise (``MODEL_ERROR_TYPES``, found by fuzzing them) with its exact message;
a hypothesis fuzz then mutates valid bodies of every endpoint and checks
the form of whatever comes back.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from service.models import FAST_ARRAYS
from service.pipeline import OPERATIONS
from service.problems import validation_problem
from v1_helpers import VALIDATION_ERROR, Api, api, assert_problem

Q = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}
EULER = {"format": "euler", "angles": [10, 20, 30], "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"}
FORMATS = (
    "'angle_2d', 'complex_2d', 'spinor_2d', 'matrix_2d', 'quaternion', 'matrix', 'euler', 'axis_angle', "
    "'rotation_vector', 'mrp'"
)

#: The pydantic error types that the v1 request models raise for some body.
MODEL_ERROR_TYPES = frozenset(
    {
        "bool_type",
        "extra_forbidden",
        "float_type",
        "greater_than_equal",
        "int_type",
        "list_type",
        "enum",
        "missing",
        "model_attributes_type",
        "model_type",
        "too_long",
        "too_short",
        "union_tag_invalid",
        "union_tag_not_found",
        "value_error",
    }
)


def convert(rotation: Any, to: Any = None, **extra: Any) -> dict[str, Any]:
    return {"rotation": rotation, "to": to if to is not None else {"format": "matrix"}, **extra}


def quaternion(value: Any, **fields: Any) -> dict[str, Any]:
    return {"format": "quaternion", "quaternion": value, **fields}


def interpolate(**fields: Any) -> dict[str, Any]:
    return {"start": Q, "end": Q, "samples": 3, **fields}


@dataclass(frozen=True)
class Case:
    kind: str  # the pydantic error type
    path: str
    body: Any
    loc: tuple[Any, ...]
    message: str


CORPUS = [
    Case(
        "enum",
        "/v1/convert",
        convert(Q, {"format": "euler", "sequence": "ZYX", "frame": "local"}),
        ("body", "to", "frame"),
        "Expected one of 'intrinsic', 'extrinsic', got 'local'",
    ),
    Case(
        "enum",
        "/v1/distance",
        {"a": Q, "b": Q, "unit": "grad"},
        ("body", "unit"),
        "Expected one of 'rad', 'deg', got 'grad'",
    ),
    Case(
        "enum",
        "/v1/convert",
        convert({**EULER, "sequence": "xxy"}),
        ("body", "rotation", "sequence"),
        "Expected one of 'XYZ', 'XZY', 'YXZ', 'YZX', 'ZXY', 'ZYX', 'XYX', 'XZX', 'YXY', 'YZY', 'ZXZ', 'ZYZ', got 'xxy'",
    ),
    Case(
        "enum",
        "/v1/interpolate",
        interpolate(method="cubic"),
        ("body", "method"),
        "Expected one of 'slerp', 'nlerp', 'nlerp_blow', 'lerp', 'squad', 'spline', 'bezier', got 'cubic'",
    ),
    Case("missing", "/v1/convert", {"rotation": Q}, ("body", "to"), "Expected the field `to`, got none"),
    Case(
        "missing",
        "/v1/convert",
        convert({"format": "euler", "angles": [1, 2, 3], "frame": "intrinsic"}),
        ("body", "rotation", "sequence"),
        "Expected the field `sequence`, got none",
    ),
    Case("missing", "/v1/convert", b"", ("body",), "Expected a JSON request body, got none"),
    Case("extra_forbidden", "/v1/convert", convert(Q, foo=1.5), ("body", "foo"), "Expected no field `foo`, got 1.5"),
    Case(
        "extra_forbidden",
        "/v1/convert",
        convert(quaternion([1, 0, 0, 0], note="x" * 60)),
        ("body", "rotation", "note"),
        "Expected no field `note`, got a string of 60 characters",
    ),
    Case(
        "extra_forbidden",
        "/v1/convert",
        convert({**Q, **{f"k{i}": i for i in range(25)}}),
        ("body", "rotation"),
        "Expected only the fields normalize, format, order, axes, preset, quaternion, got 25 unknown fields "
        "('k0', 'k1', 'k2', 'k3', 'k4', ...)",
    ),
    Case(
        "float_type",
        "/v1/convert",
        convert(quaternion(["abc", 0, 0, 0])),
        ("body", "rotation", "quaternion", 0),
        "Expected a number, got 'abc'",
    ),
    Case(
        "float_type",
        "/v1/convert",
        convert(quaternion([1, True, 0, 0])),
        ("body", "rotation", "quaternion", 1),
        "Expected a number, got true",
    ),
    Case(
        "float_type",
        "/v1/mean",
        {"rotation": quaternion([[1, 0, 0, 0]] * 2), "weights": [1, None]},
        ("body", "weights", 1),
        "Expected a number, got null",
    ),
    Case("int_type", "/v1/interpolate", interpolate(samples=2.5), ("body", "samples"), "Expected an integer, got 2.5"),
    Case(
        "bool_type",
        "/v1/convert",
        convert(quaternion([1, 0, 0, 0], normalize="yes")),
        ("body", "rotation", "normalize"),
        "Expected a boolean, got 'yes'",
    ),
    Case(
        "list_type",
        "/v1/convert",
        convert(quaternion({"w": 1})),
        ("body", "rotation", "quaternion"),
        'Expected a list, got {"w":1}',
    ),
    Case(
        "list_type",
        "/v1/convert",
        convert(quaternion({f"key{i}": i for i in range(10)})),
        ("body", "rotation", "quaternion"),
        "Expected a list, got an object with 10 fields",
    ),
    Case(
        "model_attributes_type",
        "/v1/convert",
        convert("quaternion"),
        ("body", "rotation"),
        "Expected an object, got 'quaternion'",
    ),
    Case("model_type", "/v1/convert", [Q], ("body",), "Expected an object, got a list of 1 item"),
    Case(
        "too_short",
        "/v1/convert",
        convert(quaternion([1, 0, 0])),
        ("body", "rotation", "quaternion"),
        "Expected exactly 4 items, got 3",
    ),
    Case(
        "too_long",
        "/v1/convert",
        convert(quaternion([1, 0, 0, 0, 0])),
        ("body", "rotation", "quaternion"),
        "Expected exactly 4 items, got 5",
    ),
    Case(
        "too_short",
        "/v1/convert",
        convert({"format": "matrix", "matrix": [[1, 0, 0], [0, 1], [0, 0, 1]]}),
        ("body", "rotation", "matrix", 1),
        "Expected exactly 3 items, got 2",
    ),
    Case(
        "too_short",
        "/v1/apply",
        {"rotation": Q, "vectors": [[1, 0, 0], [1, 0]]},
        ("body", "vectors", 1),
        "Expected exactly 3 items, got 2",
    ),
    Case("too_short", "/v1/compose", {"rotations": []}, ("body", "rotations"), "Expected at least 1 item, got 0"),
    Case(
        "too_short",
        "/v1/interpolate",
        {"keyframes": [{"time": 0, "rotation": Q}], "samples": 3},
        ("body", "keyframes"),
        "Expected at least 2 items, got 1",
    ),
    Case(
        "greater_than_equal",
        "/v1/interpolate",
        interpolate(samples=1),
        ("body", "samples"),
        "Expected a number >= 2, got 1",
    ),
    Case(
        "union_tag_invalid",
        "/v1/convert",
        convert({"format": "foo"}),
        ("body", "rotation", "format"),
        f"Expected `format` to be one of {FORMATS}, got 'foo'",
    ),
    Case(
        "union_tag_invalid",
        "/v1/convert",
        convert(Q, {"format": 3}),
        ("body", "to", "format"),
        f"Expected `format` to be one of {FORMATS}, got 3",
    ),
    Case(
        "union_tag_not_found",
        "/v1/convert",
        convert({"quaternion": [1, 0, 0, 0]}),
        ("body", "rotation", "format"),
        "Expected the field `format`, got none",
    ),
    Case(
        "value_error",
        "/v1/interpolate",
        {"start": Q, "samples": 3},
        ("body",),
        "Expected either `keyframes` or both `start` and `end`, got `start` without `end`",
    ),
    Case(
        "value_error",
        "/v1/interpolate",
        interpolate(times=[0.5]),
        ("body",),
        "Expected exactly one of `samples` and `times`, got both",
    ),
]


def in_form(message: str) -> bool:
    return message.startswith("Expected ") and ", got " in message


def assert_in_form(problem: dict[str, Any]) -> None:
    messages = [problem["detail"]] + [e["message"] for e in problem.get("errors", [])]
    assert all(in_form(m) for m in messages), messages


def post(api: Api, path: str, body: Any) -> Any:
    content = body if isinstance(body, bytes) else json.dumps(body).encode()
    return api.post(path, content=content, headers={"content-type": "application/json"})


def _model_error_types(case: Case) -> set[str]:
    if isinstance(case.body, bytes):
        return set()
    try:
        OPERATIONS[case.path].request.model_validate(case.body, context={FAST_ARRAYS: True})
    except ValidationError as error:
        return {e["type"] for e in error.errors()}
    return set()


@pytest.mark.parametrize("case", CORPUS, ids=[f"{c.kind}-{i}" for i, c in enumerate(CORPUS)])
def test_each_error_type_has_its_message(api: Api, case: Case) -> None:
    problem = assert_problem(
        post(api, case.path, case.body), 422, case.loc, message_start=None, problem_type=VALIDATION_ERROR
    )
    assert problem["errors"][0]["message"] == case.message
    assert_in_form(problem)
    # The detail is the first message, placed: "Expected X at `body.a[0]`, got Y".
    expected, _, got = case.message.partition(", got ")
    where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in case.loc[1:])
    assert problem["detail"] == (f"{expected} at `body{where}`, got {got}" if where else case.message)


def test_the_corpus_covers_every_error_type_of_the_models() -> None:
    raised: set[str] = set()
    for case in CORPUS:
        types = _model_error_types(case)
        assert case.kind in types or isinstance(case.body, bytes), (case, types)
        raised |= types
    assert raised == MODEL_ERROR_TYPES


def test_a_detail_counts_the_other_errors(api: Api) -> None:
    body = convert({**EULER, "frame": "local", "unit": "grad"}, {"format": "quaternion", "foo": 1})
    problem = assert_problem(post(api, "/v1/convert", body), 422, ("body", "rotation", "frame"), message_start=None)
    assert problem["detail"] == (
        "Expected one of 'intrinsic', 'extrinsic' at `body.rotation.frame`, got 'local' (and 2 more errors)"
    )
    assert_in_form(problem)


@pytest.mark.parametrize(
    ("error", "message"),
    [
        (
            {"type": "finite_number", "loc": ("x",), "msg": "Input should be a finite number", "input": float("inf")},
            "Expected a finite number, got Infinity",
        ),
        (
            {"type": "less_than", "loc": ("x",), "msg": "Input should be less than 3", "ctx": {"lt": 3}, "input": 4},
            "Expected a number < 3, got 4",
        ),
        (
            {"type": "string_type", "loc": ("x",), "msg": "Input should be a valid string", "input": [1] * 30},
            "Expected a string, got a list of 30 items",
        ),
        (
            {
                "type": "enum",
                "loc": ("x",),
                "msg": "Input should be 'a' or 'b'",
                "ctx": {"expected": "'a' or 'b'"},
                "input": "c",
            },
            "Expected one of 'a', 'b', got 'c'",
        ),
        (
            {
                "type": "too_long",
                "loc": ("x",),
                "msg": "List should have at most 2 items after validation, not 3",
                "ctx": {"field_type": "List", "max_length": 2, "actual_length": 3},
                "input": [1, 2, 3],
            },
            "Expected at most 2 items, got 3",
        ),
        (
            {
                "type": "date_parsing",
                "loc": ("x",),
                "msg": "Input should be a valid date in the format YYYY-MM-DD",
                "input": "soon",
            },
            "Expected a valid date in the format YYYY-MM-DD, got 'soon'",
        ),
        (
            {"type": "value_error", "loc": ("x",), "msg": "Value error, too odd", "input": 7},
            "Expected a valid value (too odd), got 7",
        ),
        (
            {"type": "mystery", "loc": ("x",), "msg": "Something is off"},
            "Expected a valid value (something is off), got an invalid value",
        ),
    ],
)
def test_types_the_api_does_not_raise_today_read_the_same(error: dict[str, Any], message: str) -> None:
    problem = validation_problem([error], prefix=("body",))
    assert problem.errors == [{"loc": ["body", "x"], "message": message}]
    assert in_form(problem.detail)


# The fuzz: a valid body of each endpoint, one part of it replaced, removed or added to.

BODIES = {
    "/v1/convert": [
        convert(Q),
        convert(EULER, {"format": "axis_angle", "unit": "deg"}),
        convert({"format": "matrix_2d", "matrix": [[1, 0], [0, 1]]}, {"format": "angle_2d"}),
    ],
    "/v1/compose": [{"rotations": [Q, EULER], "to": {"format": "quaternion", "order": "xyzw"}}],
    "/v1/inverse": [{"rotation": {"format": "rotation_vector", "rotation_vector": [[0, 0, 1], [1, 0, 0]]}}],
    "/v1/apply": [
        {"rotation": Q, "vectors": [[1, 0, 0], [0, 1, 0]]},
        {"rotation": {"format": "angle_2d", "angle": 1}, "vectors": [1, 0]},
    ],
    "/v1/distance": [{"a": Q, "b": {"format": "mrp", "mrp": [0, 0, 0.1]}, "unit": "deg"}],
    "/v1/from-vectors": [{"source": [1, 0, 0], "target": [0, 1, 0], "to": {"format": "spinor_2d"}}],
    "/v1/mean": [{"rotation": quaternion([[1, 0, 0, 0], [0, 1, 0, 0]], normalize=True), "weights": [1, 2]}],
    "/v1/random": [
        {"count": 3, "seed": 5, "to": {"format": "euler", "sequence": "ZYX", "frame": "extrinsic"}},
        {"seed": 5, "dimension": 2, "to": {"format": "angle_2d", "unit": "deg"}},
    ],
    "/v1/interpolate": [
        {
            "keyframes": [{"time": 0, "rotation": Q}, {"time": 1, "rotation": EULER}],
            "samples": 3,
            "method": "squad",
            "path": "direct",
        },
        {
            "start": {"format": "complex_2d", "complex": [1, 0]},
            "end": {"format": "complex_2d", "complex": [0, 1]},
            "times": [0.25, 0.5],
        },
    ],
}
CASES = [(path, body) for path, bodies in BODIES.items() for body in bodies]

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**63), 2**63 - 1)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=50),
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=12), inner, max_size=5),
    max_leaves=12,
)


def _places(doc: Any, at: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a value of ``doc``, the whole of it first."""
    places = [at]
    if isinstance(doc, dict):
        for key, value in doc.items():
            places += _places(value, (*at, key))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            places += _places(value, (*at, i))
    return places


@st.composite
def bad_requests(draw: st.DrawFn) -> tuple[str, Any]:
    path, body = draw(st.sampled_from(CASES))
    body = json.loads(json.dumps(body))
    place = draw(st.sampled_from(_places(body)))
    if not place:
        return path, draw(json_values)
    parent = body
    for part in place[:-1]:
        parent = parent[part]
    action = draw(st.sampled_from(["replace", "remove", "add", "grow"]))
    if action == "replace":
        parent[place[-1]] = draw(json_values)
    elif action == "remove":
        del parent[place[-1]]
    elif action == "add" and isinstance(parent, dict):
        parent[draw(st.text(min_size=1, max_size=12))] = draw(json_values)
    else:
        target = parent[place[-1]]
        if isinstance(target, list):
            target.extend(draw(st.lists(json_values, min_size=1, max_size=3)))
        else:
            parent[place[-1]] = [target, draw(json_values)]
    return path, body


@settings(
    max_examples=400, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(request=bad_requests())
def test_fuzzed_bodies_get_messages_in_form(api: Api, request: tuple[str, Any]) -> None:
    path, body = request
    response = post(api, path, body)
    assert response.status_code < 500, response.text
    if response.status_code >= 400:
        assert_in_form(response.json())
