"""Every call of RotationClient and AsyncRotationClient against a real server, compared with scipy to 1e-12."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Iterator
from typing import Any

import httpx
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from infra_support import ServerProcess
from rotation_client import (
    AsyncRotationClient,
    DistanceResult,
    InterpolationResult,
    RandomResult,
    ReplyWarning,
    RotationClient,
    RotationResult,
    Rotations,
    RotationServiceError,
    Target,
    VectorsResult,
)

pytestmark = pytest.mark.server

Call = Callable[..., Any]
RNG_SEED = 20261216
EULER_DEG = Target("euler", sequence="ZYX", frame="intrinsic", unit="deg")


@pytest.fixture(params=["sync", "async"])
def call(request: pytest.FixtureRequest, server: ServerProcess) -> Iterator[Call]:
    """``call(name, *args)``: the client method ``name``, through RotationClient or AsyncRotationClient."""
    if request.param == "sync":
        with RotationClient(server.base_url) as client:
            yield lambda name, *args, **kwargs: getattr(client, name)(*args, **kwargs)
        return

    def run(name: str, *args: Any, **kwargs: Any) -> Any:
        async def go() -> Any:
            async with AsyncRotationClient(server.base_url) as client:
                return await getattr(client, name)(*args, **kwargs)

        return asyncio.run(go())

    yield run


def quaternions(n: int, seed: int = 0) -> np.ndarray:
    return Rotation.random(n, rng=RNG_SEED + seed).as_quat(scalar_first=True)


def scipy_of(values: np.ndarray) -> Rotation:
    return Rotation.from_quat(values, scalar_first=True)


def same_rotations(quaternion_rotations: Rotations, expected: Rotation) -> None:
    """The reply's quaternions are ``expected`` (q and -q alike), to 1e-12, as matrices."""
    assert quaternion_rotations.format == "quaternion"
    got = scipy_of(quaternion_rotations.array).as_matrix()
    np.testing.assert_allclose(got, expected.as_matrix(), rtol=0, atol=1e-12)


def test_convert_a_batch_to_euler_echoes_every_convention(call: Call) -> None:
    q = quaternions(50)
    result = call("convert", Rotations.of("quaternion", q), EULER_DEG)
    assert isinstance(result, RotationResult) and result.warnings == ()
    rotation = result.rotation
    assert rotation.format == "euler" and dict(rotation.conventions) == {
        "sequence": "ZYX",
        "frame": "intrinsic",
        "unit": "deg",
    }
    assert rotation.array.dtype == np.float64 and rotation.array.shape == (50, 3)
    assert len(rotation) == 50 and not rotation.single
    expected = scipy_of(q).as_euler("ZYX", degrees=True)
    np.testing.assert_allclose(rotation.array, expected, rtol=0, atol=1e-12)


def test_convert_from_lists_and_xyzw_and_a_single_rotation(call: Call) -> None:
    q = quaternions(1)[0]
    xyzw = [float(q[1]), float(q[2]), float(q[3]), float(q[0])]
    result = call("convert", Rotations.of("quaternion", xyzw, order="xyzw"), Target("matrix"))
    assert result.rotation.single and len(result.rotation) == 1
    assert result.rotation.array.shape == (3, 3)
    assert dict(result.rotation.conventions) == {"convention": "column_vectors"}
    np.testing.assert_allclose(result.rotation.array, scipy_of(q).as_matrix(), rtol=0, atol=1e-12)


def test_convert_axis_angle_fields_by_name(call: Call) -> None:
    rotation = Rotations.of("axis_angle", {"axis": [[0, 0, 1], [1, 0, 0]], "angle": [90, 45]}, unit="deg")
    result = call("convert", rotation, Target("quaternion"))
    expected = Rotation.from_rotvec([[0, 0, np.pi / 2], [np.pi / 4, 0, 0]])
    same_rotations(result.rotation, expected)
    assert dict(result.rotation.conventions) == {"order": "wxyz"}


def test_a_quaternion_off_unit_norm_with_normalize_gives_a_typed_warning(call: Call) -> None:
    q = quaternions(3) * np.array([[1.0], [2.0], [1.0]])
    result = call("convert", Rotations.of("quaternion", q, normalize=True), Target("quaternion"))
    assert len(result.warnings) == 1
    (warning,) = result.warnings
    assert isinstance(warning, ReplyWarning) and warning.code == "normalized" and warning.index == 1
    assert "normalized" in warning.message
    same_rotations(result.rotation, scipy_of(q))


def test_a_zero_quaternion_is_a_422_naming_the_field(call: Call) -> None:
    with pytest.raises(RotationServiceError) as caught:
        call("convert", Rotations.of("quaternion", [0, 0, 0, 0]), Target("matrix"))
    error = caught.value
    assert error.status == 422 and error.type == "urn:rotation-service:problem:invalid-rotation"
    assert error.title == "Invalid rotation"
    assert error.detail == "Expected a non-zero quaternion, got |quaternion| = 0"
    assert error.errors == [
        {"loc": ["body", "rotation", "quaternion"], "message": "Expected a non-zero quaternion, got |quaternion| = 0"}
    ]
    assert error.request_id is not None and len(error.request_id) == 32
    assert error.problem["instance"] == "/v1/convert" and error.problem["status"] == 422
    assert str(error) == "422 Invalid rotation: Expected a non-zero quaternion, got |quaternion| = 0"


def test_a_validation_error_names_each_field(call: Call) -> None:
    with pytest.raises(RotationServiceError) as caught:
        call("convert", Rotations.of("quaternion", [1, 0, 0], order="wxzy"), Target("matrix"))
    assert caught.value.status == 422 and caught.value.type.endswith("validation-error")
    assert [e["loc"] for e in caught.value.errors] == [
        ["body", "rotation", "order"],
        ["body", "rotation", "quaternion"],
    ]


def test_compose_applies_the_first_first_and_broadcasts_a_single_rotation(call: Call) -> None:
    a, b = quaternions(20, 1), quaternions(1, 2)[0]
    result = call("compose", [Rotations.of("quaternion", a), Rotations.of("quaternion", b)])
    same_rotations(result.rotation, scipy_of(b) * scipy_of(a))


def test_compose_to_a_target(call: Call) -> None:
    a = Rotations.of("axis_angle", {"axis": [0, 0, 1], "angle": 90}, unit="deg")
    b = Rotations.of("axis_angle", {"axis": [1, 0, 0], "angle": 90}, unit="deg")
    result = call("compose", [a, b], Target("matrix", convention="row_vectors"))
    expected = (Rotation.from_rotvec([np.pi / 2, 0, 0]) * Rotation.from_rotvec([0, 0, np.pi / 2])).as_matrix()
    np.testing.assert_allclose(result.rotation.array, expected.T, rtol=0, atol=1e-12)
    assert dict(result.rotation.conventions) == {"convention": "row_vectors"}


def test_inverse_keeps_the_rotations_format_by_default(call: Call) -> None:
    angles = np.array([[30.0, 20.0, 10.0], [-100.0, 45.0, 170.0]])
    result = call("inverse", Rotations.of("euler", angles, sequence="ZYX", frame="intrinsic", unit="deg"))
    assert result.rotation.format == "euler" and result.rotation.conventions["unit"] == "deg"
    expected = Rotation.from_euler("ZYX", angles, degrees=True).inv().as_matrix()
    got = Rotation.from_euler("ZYX", result.rotation.array, degrees=True).as_matrix()
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_inverse_to_a_target(call: Call) -> None:
    q = quaternions(10, 3)
    result = call("inverse", Rotations.of("quaternion", q), Target("quaternion", order="wxyz"))
    same_rotations(result.rotation, scipy_of(q).inv())


@pytest.mark.parametrize("shape", ["one and N", "N and N", "N and one", "one and one"])
def test_apply(call: Call, shape: str) -> None:
    q, v = quaternions(30, 4), np.random.default_rng(RNG_SEED).normal(size=(30, 3))
    q_in = q[0] if shape.startswith("one") else q
    v_in = v[0] if shape.endswith("and one") else v
    result = call("apply", Rotations.of("quaternion", q_in), v_in.tolist())
    assert isinstance(result, VectorsResult) and result.vectors.shape == np.shape(scipy_of(q_in).apply(v_in))
    np.testing.assert_allclose(result.vectors, scipy_of(q_in).apply(v_in), rtol=0, atol=1e-12)
    assert result.warnings == ()


def test_apply_passes_on_the_rotations_warnings(call: Call) -> None:
    result = call("apply", Rotations.of("quaternion", [[2.0, 0, 0, 0], [1.0, 0, 0, 0]], normalize=True), [1.0, 0, 0])
    assert [(w.code, w.index) for w in result.warnings] == [("normalized", 0)]


def test_distance_pairs_batches_and_gives_a_float_for_two_single_rotations(call: Call) -> None:
    a, b = quaternions(25, 5), quaternions(25, 6)
    result = call("distance", Rotations.of("quaternion", a), Rotations.of("quaternion", b), unit="deg")
    assert isinstance(result, DistanceResult) and result.unit == "deg"
    expected = np.degrees((scipy_of(b) * scipy_of(a).inv()).magnitude())
    np.testing.assert_allclose(result.angle, expected, rtol=0, atol=1e-12)
    single = call("distance", Rotations.of("quaternion", a[0]), Rotations.of("quaternion", b[0]))
    assert isinstance(single.angle, float) and single.unit == "rad"
    assert single.angle == pytest.approx(np.radians(expected[0]), abs=1e-12)


def test_from_vectors_takes_source_onto_target(call: Call) -> None:
    rng = np.random.default_rng(RNG_SEED + 7)
    source, target = rng.normal(size=(40, 3)), rng.normal(size=(40, 3))
    result = call("from_vectors", source, target)
    rotation = scipy_of(result.rotation.array)
    source_unit = source / np.linalg.norm(source, axis=1, keepdims=True)
    target_unit = target / np.linalg.norm(target, axis=1, keepdims=True)
    np.testing.assert_allclose(rotation.apply(source_unit), target_unit, rtol=0, atol=1e-12)
    between = np.arccos(np.clip(np.sum(source_unit * target_unit, axis=1), -1, 1))  # the smallest rotation
    np.testing.assert_allclose(rotation.magnitude(), between, rtol=0, atol=1e-12)


def test_from_vectors_to_a_target(call: Call) -> None:
    result = call("from_vectors", [1, 0, 0], [0, 1, 0], Target("axis_angle", unit="deg"))
    np.testing.assert_allclose(result.rotation.values["axis"], [0, 0, 1], rtol=0, atol=1e-12)
    assert float(result.rotation.values["angle"]) == pytest.approx(90, abs=1e-12)


def test_random_is_reproducible_by_its_seed(call: Call) -> None:
    first = call("random", 5, seed=42, to=Target("quaternion"))
    again = call("random", 5, seed=42)
    assert isinstance(first, RandomResult) and first.seed == 42 and again.seed == 42
    np.testing.assert_array_equal(first.rotation.array, again.rotation.array)
    np.testing.assert_allclose(np.linalg.norm(first.rotation.array, axis=1), 1, rtol=0, atol=1e-12)
    single = call("random", dimension=2)
    assert single.rotation.format == "complex_2d" and single.rotation.single and single.seed >= 0


def test_mean_matches_scipy_weighted(call: Call) -> None:
    q, weights = quaternions(12, 8), np.arange(1.0, 13.0)
    result = call("mean", Rotations.of("quaternion", q), weights)
    assert result.rotation.single
    same_rotations(result.rotation, scipy_of(q).mean(weights))


def test_mean_to_a_target(call: Call) -> None:
    angles = [[10, 0, 0], [20, 0, 0], [30, 5, 0]]
    euler = Rotations.of("euler", angles, sequence="ZYX", frame="intrinsic", unit="deg")
    result = call("mean", euler, [1, 1, 2], to=Target("quaternion"))
    same_rotations(result.rotation, Rotation.from_euler("ZYX", angles, degrees=True).mean([1, 1, 2]))


def test_interpolate_slerp_matches_scipy(call: Call) -> None:
    keys, key_times = quaternions(4, 9), [0.0, 1.0, 2.5, 3.0]
    result = call("interpolate", Rotations.of("quaternion", keys), key_times, samples=31, to=Target("quaternion"))
    assert isinstance(result, InterpolationResult) and (result.method, result.path) == ("slerp", "shortest")
    np.testing.assert_allclose(result.times, np.linspace(0, 3, 31), rtol=0, atol=1e-15)
    same_rotations(result.rotations, Slerp(key_times, scipy_of(keys))(result.times))


def test_interpolate_at_given_times_with_a_method(call: Call) -> None:
    keys = Rotations.of("angle_2d", [30, 390], unit="deg")
    result = call("interpolate", keys, [0, 1], times=np.array([0.0, 0.5, 1.0]), method="lerp", path="direct")
    assert (result.method, result.path) == ("lerp", "direct")
    np.testing.assert_allclose(result.rotations.array, [30, 30, 30], rtol=0, atol=1e-12)


def test_formats_gives_the_catalogue_and_the_builtin_shapes_match_it(server: ServerProcess) -> None:
    from rotation_client._model import VALUE_SHAPES

    with RotationClient(server.base_url) as client:
        catalogue = client.formats()
        assert client.formats() is catalogue  # cached
    assert catalogue.limits.max_batch == 1_000_000 and catalogue.limits.tolerance == 1e-6
    assert "slerp" in catalogue.interpolation_methods
    assert {name: dict(info.value_shapes) for name, info in catalogue.formats.items()} == VALUE_SHAPES
    euler = catalogue.formats["euler"]
    assert euler.dimension == 3 and euler.conventions["frame"].default is None
    assert euler.conventions["unit"].values == ("rad", "deg") and not euler.normalizable


def test_rotations_of_names_a_bare_arrays_field_and_refuses_ambiguity() -> None:
    assert list(Rotations.of("euler", [1, 2, 3], sequence="XYZ", frame="extrinsic").values) == ["angles"]
    with pytest.raises(ValueError, match="fields \\['axis', 'angle'\\]"):
        Rotations.of("axis_angle", [0, 0, 1])
    with pytest.raises(ValueError, match="one value field, got \\['axis', 'angle'\\]"):
        _ = Rotations.of("axis_angle", {"axis": [0, 0, 1], "angle": 1}).array
    with pytest.raises(ValueError, match="Expected a known format"):
        Rotations.of("quaternions", [1, 0, 0, 0])
    angles = Rotations.of("angle_2d", [1.0, 2.0, 3.0, 4.0])
    assert len(angles) == 4 and not angles.single and Rotations.of("quaternion", [1, 0, 0, 0]).single


def test_a_reply_that_is_no_problem_gets_a_synthesized_one() -> None:
    response = httpx.Response(502, text="<html>Bad gateway</html>", headers={"x-request-id": "proxy-1"})
    error = RotationServiceError.of(response)
    assert error.problem == {
        "type": "about:blank",
        "title": "Bad Gateway",
        "status": 502,
        "detail": "<html>Bad gateway</html>",
        "request_id": "proxy-1",
    }
    assert (error.status, error.errors, error.request_id) == (502, [], "proxy-1")
    assert str(error) == "502 Bad Gateway: <html>Bad gateway</html>"
