"""The wire: the multipart .npy codec against independent ones (email, httpx's files=, np.load), and the binary
threshold against a real server."""

from __future__ import annotations

import email.parser
import email.policy
import io
import json

import httpx
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from client_support import Recorder
from infra_support import ServerProcess
from rotation_client import RotationClient, Rotations, RotationServiceError, Target
from rotation_client._wire import count_numbers, from_json, from_multipart, multipart_body, to_json


def awkward_floats(n: int) -> np.ndarray:
    """Floats whose bits are easy to lose: subnormals, -0, the extremes, long mantissas."""
    rng = np.random.default_rng(7)
    special = [0.0, -0.0, 5e-324, -2.2250738585072014e-308, 1.7976931348623157e308, 0.1, 1 / 3, -1e-300]
    return np.concatenate([special, rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, n)])


def body_bytes(document: dict, json_only: tuple[str, ...] = ()) -> tuple[str, bytes]:
    body = multipart_body(document, json_only)
    joined = b"".join(bytes(p) for p in body.pieces)
    assert len(joined) == body.length
    return body.content_type, joined


def test_the_body_parses_with_the_email_package_and_each_part_with_np_load() -> None:
    matrices = awkward_floats(9 * 20 - 8).reshape(20, 3, 3)
    angles = awkward_floats(12)
    document = {
        "rotations": [{"format": "matrix", "matrix": matrices, "normalize": True}],
        "weights": angles,
        "keyframes": [{"time": 0.5, "rotation": {"angle": angles}}],
        "single": np.float64(2.5),
    }
    content_type, data = body_bytes(document, json_only=("keyframes",))
    assert content_type.startswith("multipart/form-data; boundary=rotation-") and len(content_type) == 71
    message = email.parser.BytesParser(policy=email.policy.default).parsebytes(
        f"Content-Type: {content_type}\r\n\r\n".encode() + data
    )
    parts = list(message.iter_parts())
    names = [part.get_param("name", header="content-disposition") for part in parts]
    assert names == ["request", "rotations.0.matrix", "weights"]
    assert [part.get_content_type() for part in parts] == ["application/json", *["application/x-npy"] * 2]
    assert parts[1].get_filename() == "rotations.0.matrix.npy"
    head = json.loads(parts[0].get_payload(decode=True))
    assert head["rotations"] == [{"format": "matrix", "matrix": {"npy": "rotations.0.matrix"}, "normalize": True}]
    assert head["weights"] == {"npy": "weights"} and head["single"] == 2.5
    assert head["keyframes"][0]["rotation"]["angle"] == angles.tolist()  # kept as JSON
    for part, array in zip(parts[1:], [matrices, angles], strict=True):
        loaded = np.load(io.BytesIO(part.get_payload(decode=True)), allow_pickle=False)
        assert loaded.dtype == np.dtype("<f8") and loaded.shape == array.shape
        assert loaded.tobytes() == array.tobytes()  # every bit


def test_a_body_built_by_httpx_files_parses_back_bit_for_bit() -> None:
    vectors = awkward_floats(3 * 30 - 8).reshape(30, 3)
    fortran = np.asfortranarray(awkward_floats(12 - 8).reshape(3, 4))
    big_endian = awkward_floats(2).astype(">f8")

    def npy(array: np.ndarray) -> bytes:
        out = io.BytesIO()
        np.save(out, array)
        return out.getvalue()

    head = {"vectors": {"npy": "vectors"}, "a": {"quaternion": {"npy": "a.quaternion"}}, "b": {"npy": "b"}, "n": 1}
    files = {
        "response": (None, json.dumps(head).encode(), "application/json"),
        "vectors": ("vectors.npy", npy(vectors), "application/x-npy"),
        "a.quaternion": ("a.quaternion.npy", npy(fortran), "application/x-npy"),
        "b": ("b.npy", npy(big_endian), "application/x-npy"),
    }
    request = httpx.Request("POST", "http://example.invalid", files=files)
    first, document = from_multipart(request.headers["content-type"], request.read())
    assert first == "response" and document["n"] == 1
    assert document["vectors"].tobytes() == vectors.tobytes()
    np.testing.assert_array_equal(document["a"]["quaternion"], fortran)
    assert document["b"].dtype == np.float64 and document["b"].tobytes() == big_endian.astype("<f8").tobytes()


def test_our_body_parses_back_with_our_parser_as_views_of_the_body() -> None:
    quaternions = awkward_floats(4 * 50 - 8).reshape(50, 4)
    content_type, data = body_bytes({"rotation": {"format": "quaternion", "quaternion": quaternions}})
    first, document = from_multipart(content_type, data)
    assert first == "request"
    got = document["rotation"]["quaternion"]
    assert got.tobytes() == quaternions.tobytes() and not got.flags.owndata  # a view, no copy


def test_the_request_pieces_hold_the_array_without_a_copy() -> None:
    quaternions = np.ascontiguousarray(awkward_floats(4000 - 8).reshape(1000, 4))
    body = multipart_body({"rotation": {"quaternion": quaternions}})
    views = [p for p in body.pieces if isinstance(p, memoryview)]
    assert len(views) == 1 and views[0].nbytes == quaternions.nbytes
    assert np.shares_memory(np.frombuffer(views[0], dtype="<f8"), quaternions)


def test_json_keeps_every_bit_and_reads_lists_of_numbers_as_arrays() -> None:
    values = awkward_floats(100)
    document = from_json(to_json({"angle": values, "warnings": [{"index": 1}], "unit": "rad", "n": 3}))
    assert document["angle"].tobytes() == values.tobytes()
    assert document["warnings"] == [{"index": 1}] and document["unit"] == "rad" and document["n"] == 3
    assert count_numbers({"a": values, "b": [{"c": np.zeros((2, 3))}], "d": 1.0}) == 108 + 6


@pytest.mark.server
@pytest.mark.parametrize(("count", "binary"), [(1023, False), (1024, True)])
def test_a_request_of_at_least_the_threshold_goes_multipart_and_asks_for_a_binary_reply(
    server: ServerProcess, recorder: Recorder, count: int, binary: bool
) -> None:
    q = Rotation.random(count, rng=11).as_quat(scalar_first=True)
    with RotationClient(server.base_url, transport=recorder) as client:
        result = client.convert(Rotations.of("quaternion", q), Target("matrix"))
    (request,) = recorder.posts()
    assert request.headers["content-type"].startswith("multipart/form-data" if binary else "application/json")
    assert (request.headers.get("accept") == "multipart/form-data") is binary
    assert "transfer-encoding" not in request.headers
    assert int(request.headers["content-length"]) == len(request.content)
    assert recorder.reply_types[-1].startswith("multipart/form-data" if binary else "application/json")
    assert [r.url.path for r in recorder.requests] == ["/v1/formats", "/v1/convert"] if binary else ["/v1/convert"]
    expected = Rotation.from_quat(q, scalar_first=True).as_matrix()
    np.testing.assert_allclose(result.rotation.array, expected, rtol=0, atol=1e-12)


@pytest.mark.server
def test_binary_and_json_replies_are_the_same_bits(server: ServerProcess) -> None:
    rng = np.random.default_rng(12)
    q, v = rng.normal(size=(2000, 4)), rng.normal(size=(2000, 3))
    rotation = Rotations.of("quaternion", q, normalize=True)
    with (
        RotationClient(server.base_url, binary_threshold=1) as binary,
        RotationClient(server.base_url, binary_threshold=10**9) as plain,
    ):
        for name, args in [
            ("convert", (rotation, Target("euler", sequence="XYZ", frame="extrinsic"))),
            ("apply", (rotation, v)),
            ("distance", (rotation, Rotations.of("quaternion", q[::-1], normalize=True))),
            ("mean", (rotation, np.abs(v[:, 0]))),
            ("interpolate", (Rotations.of("quaternion", q[:3], normalize=True), [0, 1, 2])),
        ]:
            kwargs = {"times": np.linspace(0, 2, 5000)} if name == "interpolate" else {}
            a, b = getattr(binary, name)(*args, **kwargs), getattr(plain, name)(*args, **kwargs)
            assert repr(a) == repr(b), name  # arrays, conventions and warnings alike
            for field in ("rotation", "rotations", "vectors", "angle"):
                if hasattr(a, field):
                    left, right = getattr(a, field), getattr(b, field)
                    arrays = (left.values, right.values) if hasattr(left, "values") else ({0: left}, {0: right})
                    assert {k: np.asarray(x).tobytes() for k, x in arrays[0].items()} == {
                        k: np.asarray(x).tobytes() for k, x in arrays[1].items()
                    }


@pytest.mark.server
def test_an_error_comes_as_a_problem_whatever_the_wire(server: ServerProcess) -> None:
    q = np.ones((2000, 4))
    q[1500] = 0
    with RotationClient(server.base_url, binary_threshold=1) as client:
        with pytest.raises(RotationServiceError) as caught:
            client.convert(Rotations.of("quaternion", q, normalize=True), Target("matrix"))
    assert caught.value.status == 422 and caught.value.errors[0]["loc"][:3] == ["body", "rotation", "quaternion"]
