"""2D formats against closed forms, the spinor's double cover, and the 2D <-> 3D embedding."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import core
from core_helpers import quaternion_angle_between

ANGLES = np.concatenate(
    [
        np.linspace(-np.pi, np.pi, 1001),
        [0.0, -0.0, np.pi, -np.pi, 1e-12, np.pi - 1e-12, -np.pi + 1e-12, 3 * np.pi, -5.5, 100.0],
    ]
)


def wrapped(theta):
    """Closed form of the (-pi, pi] wrap."""
    out = np.arctan2(np.sin(theta), np.cos(theta))
    return np.where(out <= -np.pi, np.pi, out)


def test_angle_to_every_2d_format_is_the_closed_form():
    c, s = np.cos(ANGLES), np.sin(ANGLES)
    values = {"angle": ANGLES}
    np.testing.assert_allclose(
        core.convert("angle_2d", values, "complex_2d").values["complex"], np.c_[c, s], atol=1e-15
    )
    m = core.convert("angle_2d", values, "matrix_2d").values["matrix"]
    np.testing.assert_allclose(m, np.stack([np.c_[c, -s], np.c_[s, c]], axis=1), atol=1e-15)
    rows = core.convert("angle_2d", values, "matrix_2d", to_conventions={"convention": "row_vectors"})
    np.testing.assert_array_equal(rows.values["matrix"], m.transpose(0, 2, 1))
    spinor = core.convert("angle_2d", values, "spinor_2d").values["spinor"]
    half = wrapped(ANGLES) / 2
    # at the half turn float -pi is 1.2e-16 inside (-pi, pi], so either sign of im is right
    inside = np.abs(np.abs(wrapped(ANGLES)) - np.pi) > 1e-15
    np.testing.assert_allclose(spinor[inside], np.c_[np.cos(half), np.sin(half)][inside], atol=1e-15)
    np.testing.assert_allclose(np.abs(spinor[~inside]), [[0.0, 1.0]] * (~inside).sum(), atol=1e-15)


def test_angle_output_is_wrapped_half_open():
    out = core.convert("angle_2d", {"angle": ANGLES}, "angle_2d").values["angle"]
    assert np.all((out > -np.pi) & (out <= np.pi))
    np.testing.assert_allclose(np.exp(1j * out), np.exp(1j * ANGLES), atol=1e-13)
    # exactly -pi comes back as +pi, including atan2's -pi from a -0.0 imaginary part
    assert core.angle_from_complex(np.array([[-1.0, -0.0]]))[0] == np.pi
    assert core.convert("angle_2d", {"angle": -np.pi}, "angle_2d").values["angle"] == np.pi
    assert core.wrap_angle(np.array([-np.pi, 3 * np.pi, -3 * np.pi]))[0] == np.pi


def test_degrees():
    out = core.convert(
        "angle_2d",
        {"angle": [90.0, -180.0, 270.0]},
        "angle_2d",
        conventions={"unit": "deg"},
        to_conventions={"unit": "deg"},
    )
    np.testing.assert_allclose(out.values["angle"], [90.0, 180.0, -90.0], atol=1e-12)
    z = core.decode("angle_2d", {"angle": 90.0}, {"unit": "deg"}).hub
    np.testing.assert_allclose(z, [[0.0, 1.0]], atol=1e-16)


def test_spinor_is_canonical_and_squares_to_the_complex_number():
    z = core.complex_from_angle(ANGLES)
    s = core.spinor_from_complex(z)
    assert np.all((s[:, 0] > 0) | ((s[:, 0] == 0) & (s[:, 1] > 0)))
    np.testing.assert_allclose(core.complex_from_spinor(s), z, atol=1e-15)
    # a half turn is exactly (0, 1), whichever side it came from
    for half_turn in ([-1.0, 0.0], [-1.0, -0.0]):
        np.testing.assert_array_equal(core.spinor_from_complex(np.array([half_turn]))[0], [0.0, 1.0])


def test_spinor_double_cover():
    s = np.c_[np.cos(ANGLES / 2), np.sin(ANGLES / 2)]
    plus = core.decode("spinor_2d", {"spinor": s}).hub
    minus = core.decode("spinor_2d", {"spinor": -s}).hub
    np.testing.assert_allclose(plus, minus, atol=1e-15)
    np.testing.assert_allclose(plus, np.c_[np.cos(ANGLES), np.sin(ANGLES)], atol=1e-15)
    # the spinor rotates a vector p as s p s~ in the plane's geometric algebra, where
    # p anticommutes with the bivector: s p s~ = s^2 p, the same as z p
    p = 0.3 + 1.7j
    sc = s[:, 0] + 1j * s[:, 1]
    np.testing.assert_allclose(sc * sc * p, np.exp(1j * ANGLES) * p, atol=1e-14)


def test_matrix_2d_reads_both_conventions_and_projects(rng):
    theta = rng.uniform(-np.pi, np.pi, 500)
    m = np.stack([np.c_[np.cos(theta), -np.sin(theta)], np.c_[np.sin(theta), np.cos(theta)]], axis=1)
    z = core.decode("matrix_2d", {"matrix": m}).hub
    np.testing.assert_allclose(z, np.c_[np.cos(theta), np.sin(theta)], atol=1e-15)
    zr = core.decode("matrix_2d", {"matrix": m.transpose(0, 2, 1)}, {"convention": "row_vectors"}).hub
    np.testing.assert_array_equal(z, zr)
    noisy = m + rng.normal(scale=0.05, size=m.shape)
    decoded = core.decode("matrix_2d", {"matrix": noisy}, normalize=True)
    u, _, vt = np.linalg.svd(noisy)
    polar = u @ vt
    np.testing.assert_allclose(core.matrix_2d_from_complex(decoded.hub), polar, atol=1e-14)
    assert decoded.defect.min() > 1e-6


def test_complex_numbers_are_normalised_within_tolerance():
    decoded = core.decode("complex_2d", {"complex": [[0.6, 0.8 * (1 + 1e-7)]]})
    np.testing.assert_allclose(np.linalg.norm(decoded.hub, axis=1), 1, atol=1e-16)
    assert decoded.defect[0] == pytest.approx(0.64e-7, rel=1e-3)


def test_2d_embeds_in_3d_as_a_turn_about_plus_z():
    z = core.complex_from_angle(ANGLES)
    q = core.to_dimension(z, 2, 3)
    expected = Rotation.from_rotvec(np.c_[np.zeros((len(ANGLES), 2)), ANGLES]).as_quat(scalar_first=True)
    assert quaternion_angle_between(q, expected).max() <= 1e-15
    m = core.convert("angle_2d", {"angle": ANGLES}, "matrix").values["matrix"]
    np.testing.assert_allclose(m[:, :2, :2], core.matrix_2d_from_complex(z), atol=1e-15)
    np.testing.assert_allclose(m[:, 2], np.broadcast_to([0.0, 0, 1], (len(ANGLES), 3)), atol=1e-16)


def test_3d_about_z_comes_back_to_2d():
    theta = np.linspace(-np.pi + 1e-9, np.pi, 101)
    q = np.c_[np.cos(theta / 2), np.zeros((101, 2)), np.sin(theta / 2)]
    back = core.convert("quaternion", {"quaternion": q}, "angle_2d").values["angle"]
    np.testing.assert_allclose(back, theta, atol=1e-15)
    # -q is the same rotation
    np.testing.assert_allclose(
        core.convert("quaternion", {"quaternion": -q}, "angle_2d").values["angle"], theta, atol=1e-15
    )
    # a tilt inside the tolerance is dropped
    tilted = Rotation.from_rotvec([[5e-7, 0, 0]]) * Rotation.from_rotvec([[0, 0, 0.4]])
    angle = core.convert("quaternion", {"quaternion": tilted.as_quat(scalar_first=True)}, "angle_2d")
    assert angle.values["angle"][0] == pytest.approx(0.4, abs=1e-12)


def test_3d_off_axis_is_refused_with_the_tilt():
    q = np.array([[1.0, 0.0, 0.0, 0.0], Rotation.from_rotvec([0.0, 0.5, 0.0]).as_quat(scalar_first=True)])
    with pytest.raises(
        core.DimensionError,
        match=r"^Expected a rotation about the z axis to convert to 2D "
        r"\(tilt <= 1e-06 rad\), got tilt = 0\.5 rad",
    ) as info:
        core.convert("quaternion", {"quaternion": q}, "complex_2d")
    assert info.value.index == 1 and info.value.field == "rotation"
    with pytest.raises(core.DimensionError, match=r"got tilt = 0\.001 rad"):
        core.to_dimension(Rotation.from_rotvec([[1e-3, 0, 0]]).as_quat(scalar_first=True), 3, 2)
    assert core.to_dimension(q[:1], 3, 2, tolerance=1e-6).shape == (1, 2)
    np.testing.assert_allclose(core.tilt_of_quaternion(q), [0.0, 0.5], atol=1e-16)


def test_2d_operations_use_complex_products():
    a = core.complex_from_angle(np.array([0.5, -1.0]))
    np.testing.assert_allclose(
        core.complex_multiply(a, core.complex_conjugate(a)), [[1.0, 0.0], [1.0, 0.0]], atol=1e-16
    )
    np.testing.assert_allclose(core.angle_from_complex(core.complex_multiply(a, a)), [1.0, -2.0], atol=1e-15)


@pytest.mark.parametrize("kernels", ["c", "numpy"])
def test_a_spinor_whose_real_part_underflows_is_still_canonical(kernels: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # (-1, -5e-324) is a turn of -pi plus a subnormal: its spinor's real part, |s| / 2, rounds to 0, and then the
    # canonical one has im > 0, (0, 1) (the angle is +pi); the sign of s had given (0, -1).
    from core import _native

    monkeypatch.setattr(_native, "KERNELS", kernels)
    z = np.array([[-1.0, -5e-324], [-1.0, -1e-300], [-1.0, -0.0], [-1.0, 5e-324]])
    spinors = core.spinor_from_complex(z)
    np.testing.assert_array_equal(spinors[[0, 2, 3]], [[0.0, 1.0]] * 3)
    assert spinors[1, 0] > 0 and spinors[1, 1] == -1.0  # a real part that does not underflow keeps the sign of s
    one = core.convert("complex_2d", {"complex": [-1.0, -5e-324]}, "spinor_2d").values["spinor"]
    np.testing.assert_array_equal(one, [0.0, 1.0])
