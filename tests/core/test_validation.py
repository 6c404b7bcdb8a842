"""Validation at the edge: non-finite values, zero norms, reflections, tolerances, conventions, shapes.

Every error is a ``RotationError`` (a ``ValueError``) whose message starts
with "Expected", names its field and, for a batch, the first bad index.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import core
from core import ConventionError, InvalidRotationError, NonFiniteError, RotationError, ShapeError
from core_helpers import quaternion_angle_between

EULER = {"sequence": "ZYX", "frame": "intrinsic"}
GOOD = {
    "angle_2d": ({"angle": [0.1, 0.2, 0.3]}, {}),
    "complex_2d": ({"complex": [[1.0, 0.0]] * 3}, {}),
    "spinor_2d": ({"spinor": [[1.0, 0.0]] * 3}, {}),
    "matrix_2d": ({"matrix": [np.eye(2)] * 3}, {}),
    "quaternion": ({"quaternion": [[1.0, 0, 0, 0]] * 3}, {}),
    "matrix": ({"matrix": [np.eye(3)] * 3}, {}),
    "euler": ({"angles": [[0.1, 0.2, 0.3]] * 3}, EULER),
    "axis_angle": ({"axis": [[1.0, 0, 0]] * 3, "angle": [0.1, 0.2, 0.3]}, {}),
    "rotation_vector": ({"rotation_vector": [[0.1, 0, 0]] * 3}, {}),
    "mrp": ({"mrp": [[0.1, 0, 0]] * 3}, {}),
}
FIELDS = [(fmt, name) for fmt, (values, _) in GOOD.items() for name in values]


def test_the_table_covers_every_format():
    assert set(GOOD) == set(core.FORMATS)


@pytest.mark.parametrize(("fmt", "name"), FIELDS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_values_are_refused_with_field_and_index(fmt, name, bad):
    values, conv = GOOD[fmt]
    values = {k: np.array(v, dtype=float) for k, v in values.items()}
    broken = values[name].copy()
    broken.reshape(len(broken), -1)[2, -1] = bad
    with pytest.raises(NonFiniteError, match=rf"^Expected finite numbers in `{name}`, got {bad}") as info:
        core.decode(fmt, {**values, name: broken}, conv)
    assert info.value.field == name and info.value.index == 2


@pytest.mark.parametrize(
    ("fmt", "name", "what"),
    [
        ("quaternion", "quaternion", "quaternion"),
        ("complex_2d", "complex", "complex number"),
        ("spinor_2d", "spinor", "spinor"),
        ("axis_angle", "axis", "axis"),
    ],
)
@pytest.mark.parametrize("normalize", [False, True])
def test_zero_norms_are_refused_even_when_normalizing(fmt, name, what, normalize):
    values, conv = GOOD[fmt]
    values = {k: np.array(v, dtype=float) for k, v in values.items()}
    values[name][1] = 0.0
    with pytest.raises(InvalidRotationError, match=rf"^Expected a non-zero {what}, got \|{name}\| = 0$") as info:
        core.decode(fmt, values, conv, normalize=normalize)
    assert info.value.field == name and info.value.index == 1


def test_non_unit_quaternion_beyond_tolerance_is_refused_with_the_measured_norm():
    with pytest.raises(
        InvalidRotationError,
        match=r"^Expected a unit quaternion \(\|quaternion\| = 1 ± 1e-06\), got \|quaternion\| = 2$",
    ):
        core.decode("quaternion", {"quaternion": [2.0, 0, 0, 0]})
    with pytest.raises(InvalidRotationError, match=r"got \|quaternion\| = 1.0000100000000001$") as info:
        core.decode("quaternion", {"quaternion": [[1.0, 0, 0, 0], [1.00001, 0, 0, 0]]})
    assert info.value.index == 1
    with pytest.raises(InvalidRotationError, match=r"^Expected a unit axis \(\|axis\| = 1 ± 1e-06\), got \|axis\| = 3"):
        core.decode("axis_angle", {"axis": [0, 3.0, 0], "angle": 1.0})
    with pytest.raises(InvalidRotationError, match=r"^Expected a unit complex number \(\|complex\| = 1 ± 0.1\)"):
        core.decode("complex_2d", {"complex": [0.0, 1.5]}, tolerance=0.1)


def test_within_tolerance_is_accepted_and_projected_exactly():
    q = np.array([[0.5, 0.5, 0.5, 0.5]]) * (1 + 9e-7)
    decoded = core.decode("quaternion", {"quaternion": q})
    np.testing.assert_allclose(decoded.hub, [[0.5, 0.5, 0.5, 0.5]], atol=1e-16)
    assert decoded.defect[0] == pytest.approx(9e-7, rel=1e-6)
    decoded = core.decode("axis_angle", {"axis": [0, 0, 1 - 5e-7], "angle": 0.5})
    np.testing.assert_allclose(decoded.hub, [[np.cos(0.25), 0, 0, np.sin(0.25)]], atol=1e-16)


@pytest.mark.parametrize("order", ["wxyz", "xyzw"])
def test_normalize_projects_and_returns_the_defect(order):
    q = np.array([[0.0, 0.0, 0.0, 2.0], [3.0, 0.0, 4.0, 0.0]])
    decoded = core.decode("quaternion", {"quaternion": q}, {"order": order}, normalize=True)
    expected = q / np.linalg.norm(q, axis=1, keepdims=True)
    if order == "xyzw":
        expected = expected[:, [3, 0, 1, 2]]
    np.testing.assert_allclose(decoded.hub, expected, atol=1e-16)
    np.testing.assert_allclose(decoded.defect, [1.0, 4.0])


def test_non_orthogonal_matrix_is_refused_with_the_defect():
    m = np.eye(3)
    m[0, 1] = 0.01
    with pytest.raises(
        InvalidRotationError,
        match=r"^Expected an orthogonal matrix \(\|M\^T M - I\| <= 1e-06\), "
        r"got \|M\^T M - I\| = 0.01414",
    ) as info:
        core.decode("matrix", {"matrix": [np.eye(3), m]})
    assert info.value.field == "matrix" and info.value.index == 1
    with pytest.raises(InvalidRotationError, match=r"^Expected an orthogonal matrix"):
        core.decode("matrix_2d", {"matrix": [[1.0, 0.1], [0.0, 1.0]]})


def test_non_orthogonal_matrix_is_projected_on_request(rng):
    r = Rotation.random(50, rng=rng).as_matrix()
    m = r + rng.normal(scale=0.1, size=r.shape)
    m[np.linalg.det(m) <= 0] = r[np.linalg.det(m) <= 0]
    decoded = core.decode("matrix", {"matrix": m}, normalize=True)
    u, _, vt = np.linalg.svd(m)
    expected = Rotation.from_matrix(u @ vt).as_quat(scalar_first=True)
    assert quaternion_angle_between(decoded.hub, expected).max() <= 1e-14
    np.testing.assert_allclose(decoded.defect, core.orthogonality_defect(m), rtol=1e-14)


@pytest.mark.parametrize("normalize", [False, True])
def test_reflections_and_singular_matrices_are_always_refused(normalize):
    reflection = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(
        InvalidRotationError, match=r"^Expected a rotation matrix with det = \+1, got det = -1 \(a reflection\)"
    ) as info:
        core.decode("matrix", {"matrix": [np.eye(3), reflection]}, normalize=normalize)
    assert info.value.index == 1
    with pytest.raises(InvalidRotationError, match=r"got det = 0 \(a singular matrix\)"):
        core.decode("matrix", {"matrix": np.zeros((3, 3))}, normalize=normalize)
    with pytest.raises(InvalidRotationError, match=r"got det = -1 \(a reflection\)"):
        core.decode("matrix_2d", {"matrix": [[0.0, 1.0], [1.0, 0.0]]}, normalize=normalize)
    with pytest.raises(InvalidRotationError, match=r"got det = -0.5 \(a reflection\)"):
        core.decode("matrix", {"matrix": np.diag([1.0, 1.0, -0.5])}, normalize=normalize)


@pytest.mark.parametrize(
    ("fmt", "conv", "field", "pattern"),
    [
        (
            "euler",
            {"sequence": "XXY", "frame": "intrinsic"},
            "sequence",
            r"^Expected `sequence` to be one of 'XYZ', .*'ZYZ', got 'XXY'$",
        ),
        ("euler", {"sequence": "xyzx", "frame": "intrinsic"}, "sequence", r"got 'xyzx'$"),
        ("euler", {"sequence": 3, "frame": "intrinsic"}, "sequence", r"got 3$"),
        (
            "euler",
            {"sequence": "xyz", "frame": "local"},
            "frame",
            r"^Expected `frame` to be one of 'intrinsic', 'extrinsic', got 'local'$",
        ),
        (
            "euler",
            {"sequence": "xyz", "frame": "intrinsic", "unit": "grad"},
            "unit",
            r"^Expected `unit` to be one of 'rad', 'deg', got 'grad'$",
        ),
        ("quaternion", {"order": "zyxw"}, "order", r"^Expected `order` to be one of 'wxyz', 'xyzw', got 'zyxw'$"),
        (
            "matrix",
            {"convention": "columns"},
            "convention",
            r"^Expected `convention` to be one of 'column_vectors', 'row_vectors', got 'columns'$",
        ),
        ("matrix_2d", {"convention": "rows"}, "convention", r"got 'rows'$"),
        ("euler", {"frame": "intrinsic"}, "sequence", r"^Expected `sequence` for format 'euler', got none$"),
        ("euler", {"sequence": "xyz"}, "frame", r"^Expected `frame` for format 'euler', got none$"),
        ("matrix", {"order": "wxyz"}, "order", r"^Expected no `order` for format 'matrix', got 'wxyz'$"),
        ("mrp", {"unit": "deg"}, "unit", r"^Expected no `unit` for format 'mrp', got 'deg'$"),
    ],
)
def test_bad_conventions_are_refused(fmt, conv, field, pattern):
    values, _ = GOOD[fmt]
    with pytest.raises(ConventionError, match=pattern) as info:
        core.decode(fmt, values, conv)
    assert info.value.field == field
    with pytest.raises(ConventionError, match=pattern):
        core.encode(
            np.array([[1.0, 0, 0, 0]]) if core.FORMATS[fmt].dimension == 3 else np.array([[1.0, 0]]),
            core.FORMATS[fmt].dimension,
            fmt,
            conv,
        )


def test_bad_conventions_in_the_module_functions():
    q = np.array([[1.0, 0, 0, 0]])
    with pytest.raises(ConventionError, match="^Expected `sequence`"):
        core.euler_from_quaternion(q, "xyy", "intrinsic")
    with pytest.raises(ConventionError, match="^Expected `frame`"):
        core.quaternion_from_euler(np.zeros((1, 3)), "xyz", "Intrinsic")
    with pytest.raises(ConventionError, match="^Expected `convention`"):
        core.matrix_from_quaternion(q, convention="row")
    with pytest.raises(ConventionError, match="^Expected `order`"):
        core.components_from_quaternion(q, order="wxzy")
    with pytest.raises(ConventionError, match="^Expected `unit`"):
        core.to_radians(np.zeros(1), "degrees")


def test_unknown_format_and_missing_fields():
    with pytest.raises(
        ConventionError, match=r"^Expected `format` to be one of 'angle_2d', .*'mrp', got 'euler_angles'$"
    ):
        core.decode("euler_angles", {"angles": [0, 0, 0]})
    with pytest.raises(ShapeError, match=r"^Expected the field `quaternion` for format 'quaternion', got none$"):
        core.decode("quaternion", {"q": [1.0, 0, 0, 0]})
    with pytest.raises(ShapeError, match=r"^Expected the field `angle` for format 'axis_angle', got none$"):
        core.decode("axis_angle", {"axis": [1.0, 0, 0]})


@pytest.mark.parametrize(
    ("fmt", "values", "pattern"),
    [
        (
            "quaternion",
            {"quaternion": [1.0, 0, 0]},
            r"^Expected `quaternion` to have shape \(4,\) or \(N, 4\), got \(3,\)$",
        ),
        ("quaternion", {"quaternion": [[[1.0, 0, 0, 0]]]}, r"got \(1, 1, 4\)$"),
        (
            "quaternion",
            {"quaternion": np.zeros((0, 4))},
            r"^Expected `quaternion` to hold at least one rotation, got an empty",
        ),
        (
            "quaternion",
            {"quaternion": "wxyz"},
            r"^Expected `quaternion` to be numbers of shape \(4,\) or \(N, 4\), got str$",
        ),
        ("quaternion", {"quaternion": [[1.0, 0, 0, 0], [1.0, 0]]}, r"^Expected `quaternion` to be numbers"),
        ("matrix", {"matrix": np.eye(4)}, r"^Expected `matrix` to have shape \(3, 3\) or \(N, 3, 3\), got \(4, 4\)$"),
        (
            "matrix_2d",
            {"matrix": np.eye(3)},
            r"^Expected `matrix` to have shape \(2, 2\) or \(N, 2, 2\), got \(3, 3\)$",
        ),
        ("angle_2d", {"angle": [[0.1]]}, r"^Expected `angle` to have shape \(\) or \(N\), got \(1, 1\)$"),
        ("euler", {"angles": [0.1, 0.2]}, r"^Expected `angles` to have shape \(3,\) or \(N, 3\), got \(2,\)$"),
        (
            "axis_angle",
            {"axis": [[1.0, 0, 0]] * 2, "angle": [0.1, 0.2, 0.3]},
            r"^Expected `axis` and `angle` to hold the same number of rotations, got 2 axes and 3 angles$",
        ),
        ("axis_angle", {"axis": [1.0, 0, 0], "angle": [0.1, 0.2]}, r"got one axis and 2 angles$"),
    ],
)
def test_shape_errors(fmt, values, pattern):
    conv = EULER if fmt == "euler" else {}
    with pytest.raises(ShapeError, match=pattern):
        core.decode(fmt, values, conv)


def test_operation_errors():
    q = np.array([[1.0, 0, 0, 0]] * 3)
    with pytest.raises(
        ShapeError,
        match="^Expected `a` and `b` to hold the same number of items or one of them a single item, got 3 and 2$",
    ):
        core.distance(q, q[:2], 3)
    with pytest.raises(core.DimensionError, match="^Expected a dimension of 2 or 3, got 1$"):
        core.inverse(q, 1)


def bad_calls():
    """A spread of invalid calls, one per kind of error, for the family checks."""
    q = np.array([[1.0, 0, 0, 0]])
    return [
        lambda: core.decode("quaternion", {"quaternion": [np.nan, 0, 0, 0]}),
        lambda: core.decode("quaternion", {"quaternion": [0.0, 0, 0, 0]}),
        lambda: core.decode("quaternion", {"quaternion": [2.0, 0, 0, 0]}),
        lambda: core.decode("matrix", {"matrix": -np.eye(3)}),
        lambda: core.decode("matrix", {"matrix": 2 * np.eye(3)}),
        lambda: core.decode("euler", {"angles": [0, 0, 0]}, {"sequence": "XXY", "frame": "intrinsic"}),
        lambda: core.decode("quaternion", {"quaternion": [1.0, 0]}),
        lambda: core.decode("nope", {}),
        lambda: core.encode(Rotation.from_rotvec([0, 1.0, 0]).as_quat(scalar_first=True)[None], 3, "angle_2d"),
        lambda: core.compose([q, np.repeat(q, 2, 0), np.repeat(q, 3, 0)], 3),
        lambda: core.mean(q, 3, [-1.0]),
        lambda: core.from_two_vectors(np.zeros((1, 3)), np.ones((1, 3))),
        lambda: core.random(0, 3),
    ]


@pytest.mark.parametrize("call", bad_calls())
def test_every_error_is_a_rotation_error_reading_expected(call):
    with pytest.raises(RotationError) as info:
        call()
    error = info.value
    assert isinstance(error, ValueError)
    assert type(error) is not RotationError  # always a specific subclass
    assert str(error).startswith("Expected ") and ", got " in str(error)
    assert error.message == str(error)
    assert repr(error).startswith(f"{type(error).__name__}(") and "Expected" in repr(error)
    assert f"field={error.field!r}" in repr(error)


def test_single_input_errors_have_index_zero_and_batch_errors_the_first_bad_row():
    with pytest.raises(InvalidRotationError) as info:
        core.decode("quaternion", {"quaternion": [[1.0, 0, 0, 0], [2, 0, 0, 0], [0, 3, 0, 0]]})
    assert info.value.index == 1
    with pytest.raises(NonFiniteError) as info:
        core.decode("rotation_vector", {"rotation_vector": [[0.0, 0, 0], [0.0, 0, 0], [np.nan, 0, 0]]})
    assert info.value.index == 2
