"""Fixtures and helpers shared by the ``test_v1_*`` API tests.

Import the fixtures into a test module (``from v1_helpers import api, ...``);
pytest registers fixtures found in a module's namespace.

The client is ``infra_support.asgi_client``: the app in process through
``httpx.ASGITransport`` on an anyio portal, so tests stay synchronous (and
usable with hypothesis). Starlette's ``TestClient`` warns about ``httpx`` on
import, an error under this suite's ``filterwarnings = ["error"]``.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

import httpx
import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

from infra_support import PortalClient, asgi_client
from service.app import create_app
from service.settings import Settings

PROBLEM_JSON = "application/problem+json"
INVALID_ROTATION = "urn:rotation-service:problem:invalid-rotation"
VALIDATION_ERROR = "urn:rotation-service:problem:validation-error"
BATCH_TOO_LARGE = "urn:rotation-service:problem:batch-too-large"

#: Absolute tolerance on numbers that went through float arithmetic.
ATOL = 1e-9

SEQUENCES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ")
FRAMES = ("intrinsic", "extrinsic")


class Api:
    """The v1 client: ``api.post(path, body)`` returns an ``httpx.Response``; ``api.ok`` asserts a 200."""

    def __init__(self, client: PortalClient) -> None:
        self._client = client

    def post(self, path: str, body: Any = None, **kwargs: Any) -> httpx.Response:
        if body is not None:
            kwargs["json"] = body
        return self._client.post(path, **kwargs)

    def get(self, path: str, **kwargs: Any) -> httpx.Response:
        return self._client.get(path, **kwargs)

    def ok(self, path: str, body: Any) -> dict[str, Any]:
        """POST and return the JSON body, asserting a 200 JSON response."""
        response = self.post(path, body)
        assert response.status_code == 200, (response.status_code, response.text)
        assert response.headers["content-type"].startswith("application/json")
        return response.json()


@contextmanager
def serve(settings: Settings) -> Iterator[Api]:
    # raise_app_exceptions=False: a bug must come back as the 500 a client would see, not as a traceback.
    app = create_app(settings)
    try:
        with asgi_client(app, raise_app_exceptions=False) as client:
            yield Api(client)
    finally:
        app.state.pool.close()


@pytest.fixture(scope="module")
def api() -> Iterator[Api]:
    """A client of an app with default settings. Module-scoped: hypothesis refuses function-scoped fixtures,
    and the tests do not change the app."""
    with serve(Settings()) as client:
        yield client


@pytest.fixture(scope="module")
def small_batch_api() -> Iterator[Api]:
    """A client of an app whose MAX_BATCH is 3."""
    with serve(Settings(max_batch=3)) as client:
        yield client


# Numeric comparison


def assert_close(actual: Any, expected: Any, *, atol: float = ATOL, path: str = "body") -> None:
    """Compare JSON-like values: numbers within ``atol``, everything else exactly, the same keys and lengths."""
    if isinstance(expected, Mapping):
        assert isinstance(actual, Mapping), f"{path}: expected an object, got {actual!r}"
        assert set(actual) == set(expected), f"{path}: keys {sorted(actual)} != {sorted(expected)}"
        for key in expected:
            assert_close(actual[key], expected[key], atol=atol, path=f"{path}.{key}")
    elif isinstance(expected, np.ndarray) or (isinstance(expected, Sequence) and not isinstance(expected, str)):
        expected = expected.tolist() if isinstance(expected, np.ndarray) else expected
        assert isinstance(actual, list), f"{path}: expected a list, got {actual!r}"
        assert len(actual) == len(expected), f"{path}: length {len(actual)} != {len(expected)}"
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            assert_close(a, e, atol=atol, path=f"{path}[{i}]")
    elif isinstance(expected, bool) or expected is None or isinstance(expected, str):
        assert actual == expected, f"{path}: {actual!r} != {expected!r}"
    elif isinstance(expected, (int, float, np.floating, np.integer)):
        assert isinstance(actual, (int, float)) and not isinstance(actual, bool), f"{path}: {actual!r} is no number"
        assert abs(actual - float(expected)) <= atol, f"{path}: {actual!r} != {float(expected)!r} (atol {atol:g})"
    else:  # pragma: no cover - a bug in the test
        raise TypeError(f"cannot compare {type(expected).__name__}")


# Rotations as scipy sees them


def to_scipy(rotation: Mapping[str, Any]) -> ScipyRotation:
    """A scipy Rotation (always a batch) from a 3D rotation object of the API."""
    fmt = rotation["format"]
    unit = rotation.get("unit", "rad")
    degrees = unit == "deg"

    def rows(value: Any, rank: int) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        return array[None] if array.ndim == rank else array

    if fmt == "quaternion":
        q = rows(rotation["quaternion"], 1)
        return ScipyRotation.from_quat(q, scalar_first=rotation.get("order", "wxyz") == "wxyz")
    if fmt == "matrix":
        m = rows(rotation["matrix"], 2)
        if rotation.get("convention", "column_vectors") == "row_vectors":
            m = np.swapaxes(m, 1, 2)
        return ScipyRotation.from_matrix(m)
    if fmt == "euler":
        seq = rotation["sequence"].upper() if rotation["frame"] == "intrinsic" else rotation["sequence"].lower()
        return ScipyRotation.from_euler(seq, rows(rotation["angles"], 1), degrees=degrees)
    if fmt == "axis_angle":
        axis = rows(rotation["axis"], 1)
        angle = np.atleast_1d(np.asarray(rotation["angle"], dtype=float))
        angle = np.deg2rad(angle) if degrees else angle
        axis = axis / np.linalg.norm(axis, axis=1, keepdims=True)
        return ScipyRotation.from_rotvec(axis * angle[:, None])
    if fmt == "rotation_vector":
        return ScipyRotation.from_rotvec(rows(rotation["rotation_vector"], 1), degrees=degrees)
    if fmt == "mrp":
        return ScipyRotation.from_mrp(rows(rotation["mrp"], 1))
    if fmt in ("angle_2d", "complex_2d", "spinor_2d", "matrix_2d"):
        return ScipyRotation.from_rotvec(np.column_stack([np.zeros((len(a := planar_angles(rotation)), 2)), a]))
    raise AssertionError(f"unknown format {fmt!r}")


def planar_angles(rotation: Mapping[str, Any]) -> np.ndarray:
    """Counter-clockwise angles in radians (a batch) of a 2D rotation object of the API."""
    fmt = rotation["format"]
    if fmt == "angle_2d":
        angle = np.atleast_1d(np.asarray(rotation["angle"], dtype=float))
        return np.deg2rad(angle) if rotation.get("unit", "rad") == "deg" else angle
    if fmt == "complex_2d":
        z = np.atleast_2d(np.asarray(rotation["complex"], dtype=float))
        return np.arctan2(z[:, 1], z[:, 0])
    if fmt == "spinor_2d":
        s = np.atleast_2d(np.asarray(rotation["spinor"], dtype=float))
        return 2 * np.arctan2(s[:, 1], s[:, 0])
    if fmt == "matrix_2d":
        m = np.asarray(rotation["matrix"], dtype=float)
        m = m[None] if m.ndim == 2 else m
        if rotation.get("convention", "column_vectors") == "row_vectors":
            m = np.swapaxes(m, 1, 2)
        return np.arctan2(m[:, 1, 0], m[:, 0, 0])
    raise AssertionError(f"{fmt!r} is not a 2D format")


def assert_same_rotations(a: Mapping[str, Any], b: Mapping[str, Any], *, atol: float = 1e-7) -> None:
    """Two API rotation objects describe the same rotations (quaternions up to sign), batch for batch."""
    qa = to_scipy(a).as_quat(canonical=True)
    qb = to_scipy(b).as_quat(canonical=True)
    assert qa.shape == qb.shape, (qa.shape, qb.shape)
    dots = np.abs(np.einsum("ij,ij->i", qa, qb))
    assert np.all(dots >= 1 - atol), f"different rotations: |q_a . q_b| = {dots}"


def assert_same_planar(a: Mapping[str, Any], b: Mapping[str, Any], *, atol: float = 1e-9) -> None:
    """Two 2D API rotation objects describe the same rotations (angles equal modulo 2 pi)."""
    diff = planar_angles(a) - planar_angles(b)
    assert diff.shape == planar_angles(b).shape
    wrapped = np.abs(np.angle(np.exp(1j * diff)))
    assert np.all(wrapped <= atol), f"angles differ by {wrapped}"


def assert_problem(
    response: httpx.Response,
    status: int,
    loc: Sequence[Any] | None = None,
    *,
    message_start: str | None = "Expected",
    problem_type: str | None = None,
) -> dict[str, Any]:
    """A problem+json response with ``status``; for a 422 or 413, its first ``errors`` entry is at ``loc``."""
    assert response.status_code == status, (response.status_code, response.text)
    assert response.headers["content-type"].startswith(PROBLEM_JSON), response.headers["content-type"]
    body = response.json()
    assert {"type", "title", "status", "detail"} <= set(body), body
    assert body["status"] == status
    assert isinstance(body["title"], str) and body["title"]
    assert isinstance(body["detail"], str) and body["detail"]
    if problem_type is not None:
        assert body["type"] == problem_type, body
    if loc is not None:
        errors = body.get("errors")
        assert isinstance(errors, list) and errors, body
        assert all(set(e) == {"loc", "message"} for e in errors), errors
        assert errors[0]["loc"] == list(loc), (errors[0]["loc"], list(loc), body)
        if message_start is not None:
            assert errors[0]["message"].startswith(message_start), errors[0]["message"]
    return body


# Random inputs, seeded


def random_quaternions(count: int, seed: int) -> np.ndarray:
    """``count`` random unit quaternions (w, x, y, z), canonical (w >= 0)."""
    q = ScipyRotation.random(count, rng=np.random.default_rng(seed)).as_quat(canonical=True, scalar_first=True)
    return q


def rotation_object(rotation: ScipyRotation, fmt: str, *, single: bool = False, **conventions: str) -> dict[str, Any]:
    """An API rotation object holding scipy ``rotation`` in ``fmt`` with ``conventions``, canonical as the service
    writes it. A single scipy rotation, or ``single=True``, gives one rotation (the first of a batch)."""
    if rotation.single:
        rotation, single = ScipyRotation.from_quat(rotation.as_quat()[None]), True
    take = (lambda a: a[0].tolist()) if single else (lambda a: a.tolist())
    unit = conventions.get("unit", "rad")
    degrees = unit == "deg"
    if fmt == "quaternion":
        q = rotation.as_quat(canonical=True, scalar_first=conventions.get("order", "wxyz") == "wxyz")
        return {"format": fmt, "quaternion": take(q), **conventions}
    if fmt == "matrix":
        m = rotation.as_matrix()
        if conventions.get("convention") == "row_vectors":
            m = np.swapaxes(m, 1, 2)
        return {"format": fmt, "matrix": take(m), **conventions}
    if fmt == "euler":
        seq = conventions["sequence"]
        seq = seq.upper() if conventions["frame"] == "intrinsic" else seq.lower()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # gimbal lock on some random draws
            angles = rotation.as_euler(seq, degrees=degrees)
        return {"format": fmt, "angles": take(angles), **conventions}
    if fmt == "axis_angle":
        rv = rotation.as_rotvec()
        angle = np.linalg.norm(rv, axis=1)
        axis = rv / np.where(angle == 0, 1, angle)[:, None]
        axis[angle == 0] = [1, 0, 0]
        angle = np.rad2deg(angle) if degrees else angle
        return {
            "format": fmt,
            "axis": take(axis),
            "angle": angle[0].item() if single else angle.tolist(),
            **conventions,
        }
    if fmt == "rotation_vector":
        return {"format": fmt, "rotation_vector": take(rotation.as_rotvec(degrees=degrees)), **conventions}
    if fmt == "mrp":
        return {"format": fmt, "mrp": take(rotation.as_mrp()), **conventions}
    raise AssertionError(f"{fmt!r} is not a 3D format")


def planar_object(angles: np.ndarray, fmt: str, *, single: bool = False, **conventions: str) -> dict[str, Any]:
    """An API request object holding 2D rotations by ``angles`` (radians, a batch) in ``fmt``."""
    angles = np.asarray(angles, dtype=float)
    take = (lambda a: a[0].tolist()) if single else (lambda a: a.tolist())
    c, s = np.cos(angles), np.sin(angles)
    if fmt == "angle_2d":
        value = np.rad2deg(angles) if conventions.get("unit") == "deg" else angles
        return {"format": fmt, "angle": take(value), **conventions}
    if fmt == "complex_2d":
        return {"format": fmt, "complex": take(np.column_stack([c, s])), **conventions}
    if fmt == "spinor_2d":
        return {"format": fmt, "spinor": take(np.column_stack([np.cos(angles / 2), np.sin(angles / 2)])), **conventions}
    if fmt == "matrix_2d":
        m = np.stack([np.stack([c, -s], axis=1), np.stack([s, c], axis=1)], axis=1)
        if conventions.get("convention") == "row_vectors":
            m = np.swapaxes(m, 1, 2)
        return {"format": fmt, "matrix": take(m), **conventions}
    raise AssertionError(f"{fmt!r} is not a 2D format")


#: 3D formats with convention variants: every format and every value of each convention at least once
#: (Euler: Tait-Bryan and proper sequences, both frames, both units, upper and lower case).
SPECS_3D: list[dict[str, str]] = [
    {"format": "quaternion", "order": "wxyz"},
    {"format": "quaternion", "order": "xyzw"},
    {"format": "matrix", "convention": "column_vectors"},
    {"format": "matrix", "convention": "row_vectors"},
    {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
    {"format": "euler", "sequence": "xyz", "frame": "extrinsic", "unit": "rad"},
    {"format": "euler", "sequence": "ZXZ", "frame": "intrinsic", "unit": "rad"},
    {"format": "euler", "sequence": "yzy", "frame": "extrinsic", "unit": "deg"},
    {"format": "axis_angle", "unit": "rad"},
    {"format": "axis_angle", "unit": "deg"},
    {"format": "rotation_vector", "unit": "rad"},
    {"format": "rotation_vector", "unit": "deg"},
    {"format": "mrp"},
]
SPECS_2D: list[dict[str, str]] = [
    {"format": "angle_2d", "unit": "rad"},
    {"format": "angle_2d", "unit": "deg"},
    {"format": "complex_2d"},
    {"format": "spinor_2d"},
    {"format": "matrix_2d", "convention": "column_vectors"},
    {"format": "matrix_2d", "convention": "row_vectors"},
]


def spec_id(spec: Mapping[str, str]) -> str:
    """A short test id: ``euler-ZYX-intrinsic-deg``."""
    return "-".join(str(v) for v in spec.values())


def conventions_of(spec: Mapping[str, str]) -> dict[str, str]:
    return {k: v for k, v in spec.items() if k != "format"}


#: The conventions every output object of a format must state.
CONVENTIONS = {
    "angle_2d": {"unit"},
    "complex_2d": set(),
    "spinor_2d": set(),
    "matrix_2d": {"convention"},
    "quaternion": {"order"},
    "matrix": {"convention"},
    "euler": {"sequence", "frame", "unit"},
    "axis_angle": {"unit"},
    "rotation_vector": {"unit"},
    "mrp": set(),
}
VALUE_FIELDS = {
    "angle_2d": {"angle"},
    "complex_2d": {"complex"},
    "spinor_2d": {"spinor"},
    "matrix_2d": {"matrix"},
    "quaternion": {"quaternion"},
    "matrix": {"matrix"},
    "euler": {"angles"},
    "axis_angle": {"axis", "angle"},
    "rotation_vector": {"rotation_vector"},
    "mrp": {"mrp"},
}


def spec_of(target: Mapping[str, str]) -> dict[str, str]:
    """The target with every default filled in, as an output object must state it."""
    defaults = {"unit": "rad", "order": "wxyz", "convention": "column_vectors"}
    fmt = target["format"]
    spec = {"format": fmt, **{name: target.get(name, defaults.get(name)) for name in CONVENTIONS[fmt]}}
    if "sequence" in spec:
        spec["sequence"] = spec["sequence"].upper()
    return spec


def assert_states_conventions(rotation: Mapping[str, Any], target: Mapping[str, str]) -> None:
    """The output object has exactly its format's value fields and every convention, as the target asked."""
    fmt = target["format"]
    assert set(rotation) == {"format"} | VALUE_FIELDS[fmt] | CONVENTIONS[fmt], rotation
    assert {k: rotation[k] for k in spec_of(target)} == spec_of(target)
