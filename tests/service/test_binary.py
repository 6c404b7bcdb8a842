"""Binary batches: multipart/form-data bodies with .npy parts, both ways (``service.binary``).

Requests are built with httpx's own multipart encoder (``files=``) and replies read with Python's
``email`` package, so the server's framing is checked against independent implementations; arrays
are written by ``np.save`` and read by ``np.load``.
"""

from __future__ import annotations

import email
import email.policy
import io
import json
from typing import Any

import httpx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial.transform import Rotation as ScipyRotation

import core
from service import binary, gateway
from service.examples import binary_request, request_example
from service.pipeline import OPERATIONS
from service.settings import Settings
from v1_helpers import PROBLEM_JSON, VALIDATION_ERROR, Api, api, assert_problem, serve

MULTIPART = "multipart/form-data"
MALFORMED_MULTIPART = "urn:rotation-service:problem:malformed-multipart"
UNSUPPORTED = "urn:rotation-service:problem:unsupported-media-type"
TOO_LARGE = "urn:rotation-service:problem:content-too-large"


def refused(response: httpx.Response, status: int, kind: str) -> dict[str, Any]:
    """A problem of ``status`` and type ``kind`` whose messages read "Expected ..."; its body."""
    body = assert_problem(response, status, problem_type=kind)
    assert all(e["message"].startswith("Expected ") for e in body.get("errors", [])), body
    return body


def npy(array: Any) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.asarray(array), allow_pickle=False)
    return buffer.getvalue()


def files(request: Any, **arrays: Any) -> dict[str, Any]:
    """httpx's multipart fields: the JSON part, then one .npy part per array (bytes are sent as they are)."""
    fields: dict[str, Any] = {"request": (None, json.dumps(request).encode(), "application/json")}
    for name, array in arrays.items():
        content = array if isinstance(array, bytes) else npy(array)
        fields[name] = (f"{name}.npy", content, "application/x-npy")
    return fields


def post(api: Api, path: str, request: Any, *, accept: str | None = None, **arrays: Any) -> httpx.Response:
    headers = {"accept": accept} if accept else {}
    return api.post(path, files=files(request, **arrays), headers=headers)


def parts_of(response: httpx.Response) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """A multipart reply, read by the email package: its JSON part and its arrays by name."""
    assert response.status_code == 200, response.text
    assert response.headers["content-type"].startswith(MULTIPART + ";")
    head = f"Content-Type: {response.headers['content-type']}\r\n\r\n".encode()
    message = email.message_from_bytes(head + response.content, policy=email.policy.HTTP)
    document: dict[str, Any] | None = None
    arrays: dict[str, np.ndarray] = {}
    for part in message.iter_parts():
        name = part.get_param("name", header="content-disposition")
        data = part.get_payload(decode=True)
        if name == binary.RESPONSE_PART:
            assert part.get_content_type() == "application/json"
            document = json.loads(data)
        else:
            assert part.get_content_type() == "application/x-npy"
            assert part.get_filename() == f"{name}.npy"
            arrays[str(name)] = np.load(io.BytesIO(data), allow_pickle=False)
    assert document is not None
    return document, arrays


def substituted(document: Any, arrays: dict[str, np.ndarray]) -> Any:
    """``document`` with every ``{"npy": name}`` replaced by its array, as a list; every array used once."""
    unused = set(arrays)

    def visit(item: Any) -> Any:
        if isinstance(item, dict):
            if set(item) == {"npy"}:
                unused.remove(item["npy"])
                return arrays[item["npy"]].tolist()
            return {key: visit(value) for key, value in item.items()}
        if isinstance(item, list):
            return [visit(value) for value in item]
        return item

    result = visit(document)
    assert not unused, unused
    return result


def as_binary(document: Any) -> tuple[Any, dict[str, np.ndarray]]:
    """A JSON request with each list of numbers moved to an array part, named by its place."""
    envelope, names = binary_request(document)
    arrays = {}
    for name in names:
        value = document
        for key in name.split("."):
            value = value[int(key)] if isinstance(value, list) else value[key]
        arrays[name] = np.asarray(value, dtype=np.float64)
    return envelope, arrays


def quaternions(n: int, seed: int = 1) -> np.ndarray:
    return ScipyRotation.random(n, random_state=seed).as_quat()  # xyzw


XYZW = {"rotation": {"format": "quaternion", "order": "xyzw", "quaternion": {"npy": "q"}}, "to": {"format": "matrix"}}


# Every operation, both ways


#: The operations whose requests hold no array of numbers.
NO_ARRAYS = {"/v1/random"}


def test_every_other_operations_example_holds_number_arrays() -> None:
    assert {path for path, op in OPERATIONS.items() if not as_binary(request_example(op))[1]} == NO_ARRAYS


@pytest.mark.parametrize("path", sorted(set(OPERATIONS) - NO_ARRAYS))
def test_every_operation_takes_its_arrays_in_binary_and_answers_as_json_does(api: Api, path: str) -> None:
    request = request_example(OPERATIONS[path])
    expected = api.ok(path, request)
    envelope, arrays = as_binary(request)
    response = post(api, path, envelope, **arrays)
    assert response.status_code == 200, response.text
    assert response.json() == expected


@pytest.mark.parametrize("path", sorted(OPERATIONS))
def test_every_operation_answers_in_binary_when_asked(api: Api, path: str) -> None:
    request = request_example(OPERATIONS[path])
    expected = api.ok(path, request)
    response = api.post(path, request, headers={"accept": MULTIPART})
    document, arrays = parts_of(response)
    assert substituted(document, arrays) == expected
    references = json.dumps(document).count('{"npy": ')
    assert references == len(arrays)


def test_the_openapi_document_describes_each_operations_binary_form(api: Api) -> None:
    document = api.get("/openapi.json").json()
    for path, op in OPERATIONS.items():
        operation = document["paths"][path]["post"]
        form = operation["requestBody"]["content"][MULTIPART]
        envelope, arrays = as_binary(request_example(op))
        assert form["schema"]["properties"]["request"]["example"] == envelope
        assert set(form["schema"]["properties"]) == {"request", *arrays}
        assert form["encoding"]["request"] == {"contentType": "application/json"}
        assert all(form["encoding"][name] == {"contentType": "application/x-npy"} for name in arrays)
        reply = operation["responses"]["200"]["content"][MULTIPART]
        assert reply["schema"]["required"] == ["response"]
        sent, sent_arrays = parts_of(api.post(path, request_example(op), headers={"accept": MULTIPART}))
        shown = reply["examples"]["binary"]["value"]
        assert shown == {"response": sent} | {
            name: f"(.npy, float64, shape {a.shape})" for name, a in sent_arrays.items()
        }
        if arrays:  # the documented form works: the example's envelope and its arrays
            assert post(api, path, envelope, **arrays).json() == api.ok(path, request_example(op))


def test_the_bits_round_trip_exactly_against_the_core(api: Api) -> None:
    q = quaternions(500)
    document, arrays = parts_of(post(api, "/v1/convert", XYZW, accept=MULTIPART, q=q))
    assert document == {
        "rotation": {"format": "matrix", "matrix": {"npy": "rotation.matrix"}, "convention": "column_vectors"},
        "warnings": [],
    }
    expected = core.convert("quaternion", {"quaternion": q}, "matrix", conventions={"order": "xyzw"})
    assert arrays["rotation.matrix"].dtype == np.dtype("<f8")
    assert arrays["rotation.matrix"].tobytes() == expected.values["matrix"].tobytes()
    np.testing.assert_allclose(arrays["rotation.matrix"], ScipyRotation.from_quat(q).as_matrix(), atol=1e-15)


@pytest.mark.parametrize("n", [5, 20_000])  # inline, and through the pool (a body above INLINE_BYTES)
def test_inline_and_pooled_binary_requests_give_the_cores_bits(api: Api, n: int) -> None:
    q = quaternions(n)
    assert (len(npy(q)) > gateway.INLINE_BYTES) is (n > 1000)
    _, arrays = parts_of(post(api, "/v1/convert", XYZW, accept=MULTIPART, q=q))
    expected = core.convert("quaternion", {"quaternion": q}, "matrix", conventions={"order": "xyzw"})
    assert arrays["rotation.matrix"].tobytes() == expected.values["matrix"].tobytes()


def test_a_small_body_with_big_work_answers_in_binary_from_the_pool(api: Api) -> None:
    request = {"count": 50_000, "seed": 3, "to": {"format": "matrix"}}
    document, arrays = parts_of(api.post("/v1/random", request, headers={"accept": MULTIPART}))
    assert document["seed"] == 3 and document["rotation"]["matrix"] == {"npy": "rotation.matrix"}
    expected = core.encode(core.random(50_000, 3, 3), 3, "matrix").values["matrix"]
    assert arrays["rotation.matrix"].tobytes() == expected.tobytes()


# Shapes, dtypes and the .npy layout


def test_a_fortran_ordered_array_reads_as_its_values(api: Api) -> None:
    q = np.asfortranarray(quaternions(50))
    assert b"'fortran_order': True" in npy(q)
    _, arrays = parts_of(post(api, "/v1/convert", XYZW, accept=MULTIPART, q=q))
    np.testing.assert_allclose(arrays["rotation.matrix"], ScipyRotation.from_quat(q).as_matrix(), atol=1e-15)


def test_one_rotation_may_come_as_an_array_of_its_own_shape(api: Api) -> None:
    body = post(api, "/v1/convert", XYZW, q=np.array([0.0, 0.0, 0.0, 1.0])).json()
    assert body["rotation"]["matrix"] == np.eye(3).tolist()


@pytest.mark.parametrize(
    ("array", "message"),
    [
        (np.ones((3, 4), dtype="<f4"), "got descr '<f4'; convert with .astype('<f8')"),
        (np.ones((3, 4), dtype="<i8"), "got descr '<i8'"),
        (np.ones((3, 4), dtype=">f8"), "got descr '>f8'"),
    ],
)
def test_anything_but_little_endian_float64_is_refused(api: Api, array: np.ndarray, message: str) -> None:
    response = post(api, "/v1/convert", XYZW, q=array)
    problem = refused(response, 422, VALIDATION_ERROR)
    assert problem["errors"][0]["loc"] == ["body", "rotation", "quaternion"]
    assert message in problem["errors"][0]["message"]


@pytest.mark.parametrize(
    ("array", "message"),
    [
        (np.ones((3, 3)), "Expected values of shape (4,) or (N, 4) (N > 0), got an array of shape (3, 3)"),
        (np.ones((0, 4)), "got an array of shape (0, 4)"),
        (np.ones((2, 2, 4)), "got an array of shape (2, 2, 4)"),
    ],
)
def test_a_wrong_shape_names_the_shapes_it_takes(api: Api, array: np.ndarray, message: str) -> None:
    problem = refused(post(api, "/v1/convert", XYZW, q=array), 422, VALIDATION_ERROR)
    assert message in problem["errors"][0]["message"]
    assert problem["errors"][0]["loc"] == ["body", "rotation", "quaternion"]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_numbers_are_refused_with_their_index(api: Api, bad: float) -> None:
    q = quaternions(10)
    q[7, 2] = bad
    problem = refused(post(api, "/v1/convert", XYZW, q=q), 422, VALIDATION_ERROR)
    assert problem["errors"][0]["message"] == f"Expected finite numbers, got {bad} at index [7, 2]"


def test_a_quaternion_off_the_unit_sphere_is_located_by_its_row(api: Api) -> None:
    q = quaternions(10)
    q[4] = [0.0, 0.0, 0.0, 0.0]
    problem = refused(post(api, "/v1/convert", XYZW, q=q), 422, "urn:rotation-service:problem:invalid-rotation")
    assert problem["errors"][0]["loc"] == ["body", "rotation", "quaternion", 4]


def test_vectors_weights_and_times_take_arrays_and_check_their_shapes(api: Api) -> None:
    rotation = {"format": "quaternion", "quaternion": [1, 0, 0, 0]}
    vectors = np.arange(12.0).reshape(4, 3)
    body = post(api, "/v1/apply", {"rotation": rotation, "vectors": {"npy": "v"}}, v=vectors).json()
    assert body["vectors"] == vectors.tolist()
    problem = refused(
        post(api, "/v1/apply", {"rotation": rotation, "vectors": {"npy": "v"}}, v=np.ones((4, 5))),
        422,
        VALIDATION_ERROR,
    )
    assert "Expected vectors of shape (2,) or (3,) or (N, 2) or (N, 3)" in problem["detail"]
    mean = {"rotation": {"format": "angle_2d", "angle": {"npy": "a"}}, "weights": {"npy": "w"}}
    body = post(api, "/v1/mean", mean, a=np.array([0.1, 0.3]), w=np.array([1.0, 3.0])).json()
    as_json = {"rotation": {"format": "angle_2d", "angle": [0.1, 0.3]}, "weights": [1.0, 3.0]}
    assert body == api.ok("/v1/mean", as_json)
    problem = refused(post(api, "/v1/mean", mean, a=np.array([0.1, 0.3]), w=np.array(1.0)), 422, VALIDATION_ERROR)
    assert problem["errors"][0]["loc"] == ["body", "weights"]


# References and parts


@pytest.mark.parametrize(
    ("request_body", "arrays", "loc", "message"),
    [
        (
            XYZW,
            {},
            ["body", "rotation", "quaternion"],
            "Expected a part of that name for the reference 'q', got parts none",
        ),
        (XYZW, {"q": None, "extra": None}, ["body"], "got unreferenced 'extra'"),
        (
            {
                "a": {"format": "quaternion", "quaternion": {"npy": "q"}},
                "b": {"format": "quaternion", "quaternion": {"npy": "q"}},
            },
            {"q": None},
            ["body", "b", "quaternion"],
            "Expected once for the reference 'q'",
        ),
    ],
)
def test_every_part_is_referenced_exactly_once(
    api: Api, request_body: Any, arrays: dict[str, Any], loc: list[Any], message: str
) -> None:
    filled = {name: quaternions(3) for name in arrays}
    path = "/v1/distance" if "a" in request_body else "/v1/convert"
    problem = refused(post(api, path, request_body, **filled), 422, VALIDATION_ERROR)
    assert any(e["loc"] == loc and message in e["message"] for e in problem["errors"]), problem


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"PK\x03\x04 a zip", "got a part that does not start as an .npy file does"),
        (npy(np.ones((3, 4)))[:-8], "got 88 bytes of data for shape (3, 4) (96 bytes)"),
        (npy(np.ones((3, 4))) + b"\0" * 8, "got 104 bytes of data for shape (3, 4) (96 bytes)"),
        (b"\x93NUMPY\x01\x00\x10\x00{'descr': '<f8'}\n", "without exactly the keys"),
        (b"\x93NUMPY\x01\x00\x10\x00__import__('os')", "no Python literal"),
        (b"\x93NUMPY\x01\x00\xff\xff" + b" " * 20, "an .npy header of 65535 bytes"),
        (b"\x93NUMPY\x09\x00\x10\x00" + b" " * 20, ".npy format version 9.0"),
    ],
)
def test_a_broken_npy_part_is_refused_with_what_is_wrong(api: Api, content: bytes, message: str) -> None:
    problem = refused(post(api, "/v1/convert", XYZW, q=content), 422, VALIDATION_ERROR)
    assert message in problem["errors"][0]["message"], problem


def test_a_pickled_object_array_is_never_loaded(api: Api) -> None:
    buffer = io.BytesIO()
    np.save(buffer, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    problem = refused(post(api, "/v1/convert", XYZW, q=buffer.getvalue()), 422, VALIDATION_ERROR)
    assert "got descr '|O'" in problem["errors"][0]["message"]


def raw(api: Api, body: bytes, content_type: str = "multipart/form-data; boundary=b0undary") -> httpx.Response:
    return api.post("/v1/convert", content=body, headers={"content-type": content_type})


def framed(*parts: bytes, boundary: bytes = b"b0undary") -> bytes:
    return b"".join(b"--" + boundary + b"\r\n" + part + b"\r\n" for part in parts) + b"--" + boundary + b"--\r\n"


REQUEST_PART = b'Content-Disposition: form-data; name="request"\r\nContent-Type: application/json\r\n\r\n' + (
    json.dumps({"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "to": {"format": "matrix"}}).encode()
)


def test_a_hand_framed_body_is_read() -> None:
    with serve(Settings()) as api:
        assert raw(api, framed(REQUEST_PART)).json()["rotation"]["matrix"] == np.eye(3).tolist()
        # a preamble, transport padding after a delimiter and no Content-Type on the JSON part are all RFC 2046's
        lenient = b"preamble\r\n" + framed(REQUEST_PART.replace(b"\r\nContent-Type: application/json", b""))
        assert raw(api, lenient.replace(b"b0undary\r\n", b"b0undary  \r\n", 1)).status_code == 200


@pytest.mark.parametrize(
    ("body", "content_type", "status", "kind", "message"),
    [
        (framed(REQUEST_PART), "multipart/form-data", 400, MALFORMED_MULTIPART, "with a boundary of 1 to 70"),
        (b"no delimiter at all", None, 400, MALFORMED_MULTIPART, "to start with its boundary delimiter"),
        (framed(REQUEST_PART)[:-30], None, 400, MALFORMED_MULTIPART, "to end with the boundary delimiter"),
        (b"--b0undary\r\nno blank line", None, 400, MALFORMED_MULTIPART, "headers within 4096 bytes"),
        (framed(b"Content-Disposition: form-data\r\n\r\n{}"), None, 400, MALFORMED_MULTIPART, "name=..."),
        (framed(b"Content-Disposition: attachment; name=x\r\n\r\n{}"), None, 400, MALFORMED_MULTIPART, "form-data"),
        (framed(b'Content-Disposition: form-data; name="a b"\r\n\r\n{}'), None, 400, MALFORMED_MULTIPART, "part names"),
        (framed(b"Garbage line\r\n\r\n{}"), None, 400, MALFORMED_MULTIPART, "'Name: value' lines"),
        (framed(REQUEST_PART, REQUEST_PART), None, 400, MALFORMED_MULTIPART, "got 'request' twice"),
        (
            framed(b'Content-Disposition: form-data; name="q"\r\n\r\n'),
            None,
            400,
            MALFORMED_MULTIPART,
            "named 'request'",
        ),
        (
            framed(*[b'Content-Disposition: form-data; name="p%d"\r\n\r\n' % i for i in range(65)]),
            None,
            400,
            MALFORMED_MULTIPART,
            "at most 64 parts",
        ),
        (
            framed(REQUEST_PART.replace(b"application/json", b"text/plain")),
            None,
            415,
            UNSUPPORTED,
            "part 'request' as application/json, got 'text/plain'",
        ),
        (
            framed(REQUEST_PART, b'Content-Disposition: form-data; name="q"\r\nContent-Type: image/png\r\n\r\n'),
            None,
            415,
            UNSUPPORTED,
            "part 'q' as application/x-npy, got 'image/png'",
        ),
        (
            framed(REQUEST_PART.replace(b"\r\n\r\n", b"\r\nContent-Transfer-Encoding: base64\r\n\r\n", 1)),
            None,
            415,
            UNSUPPORTED,
            "Content-Transfer-Encoding 'base64'",
        ),
    ],
)
def test_broken_framing_is_refused_with_what_is_wrong(
    api: Api, body: bytes, content_type: str | None, status: int, kind: str, message: str
) -> None:
    response = raw(api, body, content_type or "multipart/form-data; boundary=b0undary")
    problem = refused(response, status, kind)
    assert message in problem["detail"], problem


# Limits


def test_multipart_bodies_have_their_own_limit_sized_by_max_batch() -> None:
    with serve(Settings(max_batch=100, max_body_bytes=4000)) as small:
        q = quaternions(100)  # 3,200 bytes of data: within 100 x 160
        assert post(small, "/v1/convert", XYZW, q=q).status_code == 200
        response = post(small, "/v1/convert", XYZW, q=quaternions(600))  # 19,200 bytes > 16,000
        problem = refused(response, 413, TOO_LARGE)
        assert "at most 16000 bytes" in problem["detail"]
        # the JSON limit is untouched
        json_body = {"rotation": {"format": "quaternion", "quaternion": q.tolist()}, "to": {"format": "matrix"}}
        refused(small.post("/v1/convert", json_body), 413, TOO_LARGE)


def test_a_million_matrices_fit_the_default_binary_limit() -> None:
    limit = Settings().binary_body_bytes
    two_batches = 2 * len(npy(np.zeros((1_000_000, 3, 3))))
    assert two_batches + 4096 <= limit


def test_max_batch_counts_binary_batches(api: Api) -> None:
    with serve(Settings(max_batch=10)) as small:
        problem = refused(
            post(small, "/v1/convert", XYZW, q=quaternions(11)), 413, "urn:rotation-service:problem:batch-too-large"
        )
        assert problem["errors"][0]["loc"] == ["body", "rotation"]


# Negotiation


@pytest.mark.parametrize(
    ("accept", "multipart"),
    [
        (None, False),
        ("application/json", False),
        ("*/*", False),
        ("multipart/form-data", True),
        ("application/json;q=0.5, multipart/form-data", True),
        ("Multipart/Form-Data; q=0.9", True),
        ("multipart/form-data;q=0", False),
    ],
)
def test_the_reply_is_multipart_only_when_asked(api: Api, accept: str | None, multipart: bool) -> None:
    body = {"rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]}, "to": {"format": "matrix"}}
    response = api.post("/v1/convert", body, headers={"accept": accept} if accept else {})
    assert response.status_code == 200
    assert response.headers["content-type"].startswith(MULTIPART if multipart else "application/json")


def test_problems_are_problem_json_whatever_the_accept(api: Api) -> None:
    body = {"rotation": {"format": "quaternion", "quaternion": [0, 0, 0, 0]}, "to": {"format": "matrix"}}
    response = api.post("/v1/convert", body, headers={"accept": MULTIPART})
    refused(response, 422, "urn:rotation-service:problem:invalid-rotation")


def test_lone_numbers_stay_in_the_json_of_a_multipart_reply(api: Api) -> None:
    request = {"a": {"format": "angle_2d", "angle": 0.5}, "b": {"format": "angle_2d", "angle": 0.25}}
    document, arrays = parts_of(api.post("/v1/distance", request, headers={"accept": MULTIPART}))
    assert document == {"angle": 0.25, "unit": "rad", "warnings": []} and arrays == {}


# The codec alone


@settings(max_examples=200, deadline=None)
@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=5)), st.booleans())
def test_npy_array_reads_what_np_save_writes(array: np.ndarray, fortran: bool) -> None:
    array = np.asfortranarray(array) if fortran else array
    read = binary.npy_array(memoryview(npy(array)))
    assert read.shape == array.shape and read.tobytes() == np.ascontiguousarray(array).tobytes()
    assert not read.flags.writeable  # a view on the body: the core never writes into its inputs


@settings(max_examples=100, deadline=None)
@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=3, min_side=1, max_side=6)))
def test_np_load_reads_what_npy_header_heads(array: np.ndarray) -> None:
    loaded = np.load(io.BytesIO(binary.npy_header(array) + array.tobytes()))
    assert loaded.tobytes() == array.tobytes() and loaded.shape == array.shape


def test_a_reply_is_read_by_the_email_package() -> None:
    document = {
        "rotation": {"format": "matrix", "matrix": np.eye(3)[None].repeat(2, 0)},
        "times": np.arange(2.0),
        "n": 1.5,
    }
    media_type, pieces = binary.reply(document)
    head = f"Content-Type: {media_type}\r\n\r\n".encode()
    body = b"".join(bytes(p) for p in pieces)
    message = email.message_from_bytes(head + body, policy=email.policy.HTTP)
    names = [part.get_param("name", header="content-disposition") for part in message.iter_parts()]
    assert names == ["response", "rotation.matrix", "times"]
    assert json.loads(next(message.iter_parts()).get_payload(decode=True)) == {
        "rotation": {"format": "matrix", "matrix": {"npy": "rotation.matrix"}},
        "times": {"npy": "times"},
        "n": 1.5,
    }


VALID = framed(
    REQUEST_PART.replace(b'"quaternion": [1, 0, 0, 0]', b'"quaternion": {"npy": "q"}'),
    b'Content-Disposition: form-data; name="q"; filename="q.npy"\r\nContent-Type: application/x-npy\r\n\r\n'
    + npy(quaternions(3)),
)


def test_the_fuzzing_seed_body_is_valid(api: Api) -> None:
    assert raw(api, VALID).status_code == 200


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_a_mangled_binary_body_is_never_a_server_error(api: Api, data: st.DataObject) -> None:
    body = bytearray(VALID)
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(body)))
        action = data.draw(st.sampled_from(["cut", "flip", "insert", "delete"]))
        if action == "cut":
            del body[at:]
        elif action == "flip" and at < len(body):
            body[at] ^= data.draw(st.integers(1, 255))
        elif action == "insert":
            body[at:at] = data.draw(st.sampled_from([b"\r\n", b"--b0undary", b"\r\n\r\n", b'"', b";", b"\x93NUMPY"]))
        else:
            del body[at : at + data.draw(st.integers(1, 40))]
    response = raw(api, bytes(body))
    assert response.status_code in (200, 400, 413, 415, 422), response.text
    if response.status_code != 200:
        assert response.headers["content-type"] == PROBLEM_JSON
        assert response.json()["detail"].startswith("Expected ")
