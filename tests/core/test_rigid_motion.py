"""Rigid motion over time and across bones: screw interpolation (sclerp), decoupled slerp + lerp, and
blending for skinning (DLB and the linear blend), with the candy-wrapper volume loss."""

from __future__ import annotations

import numpy as np
import pytest
import pytransform3d.transformations as pt
from scipy.linalg import expm, logm
from scipy.spatial.transform import Rotation

import core
from core import rigid
from core_helpers import random_quaternions

MATRIX = rigid.transform_spec("transform_matrix")


def _random_hub(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([random_quaternions(rng, n), rng.normal(scale=2.0, size=(n, 3))], axis=1)


def _matrices(hub: np.ndarray, dimension: int = 3) -> np.ndarray:
    return rigid.encode_transforms(hub, dimension, MATRIX).values["matrix"]


def _screw(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """The screw motion A expm(s logm(A^-1 B)) of 4x4 matrices, by scipy's matrix logarithm and exponential."""
    return a @ expm(s * np.real(logm(np.linalg.solve(a, b))))


def test_sclerp_is_the_screw_motion_of_the_matrix_logarithm() -> None:
    hub = _random_hub(1, 40)
    times = np.linspace(0, 1, 9)
    for a, b in zip(hub[::2], hub[1::2], strict=True):
        out = rigid.TransformInterpolator("sclerp", [0, 1], np.stack([a, b]), dimension=3)(times)
        ma, mb = _matrices(np.stack([a, b]))
        for s, m in zip(times, _matrices(out), strict=True):
            assert np.abs(m - _screw(ma, mb, s)).max() <= 1e-9


def test_sclerp_matches_pytransform3d() -> None:
    hub = _random_hub(2, 40)
    times = np.linspace(0, 1, 7)
    for a, b in zip(hub[::2], hub[1::2], strict=True):
        if a[:4] @ b[:4] < 0:  # pytransform3d keeps the signs as given: path 'direct' in our terms
            b = b * np.array([-1, -1, -1, -1, 1, 1, 1])
        for path in ("shortest", "direct"):
            out = rigid.TransformInterpolator("sclerp", [0, 1], np.stack([a, b]), dimension=3, path=path)(times)
            start, end = (pt.dual_quaternion_from_pq(np.r_[k[4:], k[:4]]) for k in (a, b))
            for s, mine in zip(times, out, strict=True):
                pq = pt.pq_from_dual_quaternion(pt.dual_quaternion_sclerp(start, end, s))
                sign = 1.0 if mine[:4] @ pq[3:] >= 0 else -1.0
                assert np.abs(mine[4:] - pq[:3]).max() <= 1e-12
                assert np.abs(sign * mine[:4] - pq[3:]).max() <= 1e-12


def test_direct_sclerp_takes_the_long_way_as_given_and_refuses_opposite_keys() -> None:
    a = np.array([1.0, 0, 0, 0, 0, 0, 0])
    b = np.array([-np.cos(0.25), 0, 0, -np.sin(0.25), 1, 0, 0])  # a 0.5 rad turn about z, sign flipped
    shortest = rigid.TransformInterpolator("sclerp", [0, 1], np.stack([a, b]), dimension=3)([0.5])
    direct = rigid.TransformInterpolator("sclerp", [0, 1], np.stack([a, b]), dimension=3, path="direct")([0.5])
    angle = lambda hub: Rotation.from_quat(hub[:, :4], scalar_first=True).magnitude()[0]  # noqa: E731
    assert angle(shortest) == pytest.approx(0.25)
    assert angle(direct) == pytest.approx(np.pi - 0.25 + np.pi - np.pi)  # half of 2 pi - 0.5
    opposite = np.stack([a, a * np.array([-1, -1, -1, -1, 1, 1, 1])])
    with pytest.raises(core.InterpolationError, match="q and -q at keyframes 0 and 1"):
        rigid.TransformInterpolator("sclerp", [0, 1], opposite, dimension=3, path="direct")


def test_sclerp_goes_through_every_key_at_constant_speed() -> None:
    hub = _random_hub(3, 4)
    times = np.array([0.0, 1.0, 3.0, 3.5])
    interpolator = rigid.TransformInterpolator("sclerp", times, hub, dimension=3)
    assert np.abs(_matrices(interpolator(times)) - _matrices(hub)).max() <= 1e-12
    samples = np.linspace(1.0, 3.0, 11)  # one segment: equal steps are equal screw displacements
    out = interpolator(samples)
    steps = rigid.compose_transforms([out[1:], rigid.inverse_transforms(out[:-1], 3)], 3)
    angle, length = rigid.distance_transforms(steps, steps[:1], 3)
    assert np.abs(angle).max() <= 1e-12 and np.abs(length).max() <= 1e-12


def test_slerp_turns_by_slerp_and_moves_on_a_straight_line() -> None:
    hub = _random_hub(4, 3)
    times = [0.0, 1.0, 2.0]
    samples = np.linspace(0, 2, 21)
    out = rigid.TransformInterpolator("slerp", times, hub, dimension=3)(samples)
    expected = core.make_interpolator("slerp", times, hub[:, :4], dimension=3)(samples)
    assert np.abs(out[:, :4] - expected).max() <= 1e-15
    for k, s in enumerate(samples):
        i = min(int(s), 1)
        f = s - i
        assert np.abs(out[k, 4:] - ((1 - f) * hub[i, 4:] + f * hub[i + 1, 4:])).max() <= 1e-14


def test_2d_interpolation_stays_in_the_plane() -> None:
    keys = np.array([[1.0, 0, 0, 0], [0.0, 1.0, 2.0, 1.0], [-1.0, 0.0, 0.0, 3.0]])
    for method in ("sclerp", "slerp"):
        out = rigid.TransformInterpolator(method, [0, 1, 2], keys, dimension=2)(np.linspace(0, 2, 9))
        assert out.shape == (9, 4)
        assert np.abs(np.linalg.norm(out[:, :2], axis=1) - 1).max() <= 1e-15
        assert np.abs(out[[0, 4, 8]] - keys).max() <= 1e-12
    embedded = rigid.TransformInterpolator("sclerp", [0, 1, 2], rigid.transforms_to_dimension(keys, 2, 3), dimension=3)
    in_3d = rigid.encode_transforms(embedded(np.linspace(0, 2, 9)), 3, rigid.transform_spec("transform_matrix_2d"))
    planar = rigid.TransformInterpolator("sclerp", [0, 1, 2], keys, dimension=2)(np.linspace(0, 2, 9))
    assert np.abs(in_3d.values["matrix"] - _matrices(planar, 2)[:, [0, 1, 3]][:, :, [0, 1, 3]]).max() <= 1e-12


def test_interpolation_refuses_bad_keyframes_and_times() -> None:
    hub = _random_hub(5, 2)
    with pytest.raises(core.InterpolationError, match="strictly increasing"):
        rigid.TransformInterpolator("sclerp", [1, 1], hub, dimension=3)
    with pytest.raises(core.InterpolationError, match=r"Expected every time in \[0, 1\], got 2"):
        rigid.TransformInterpolator("slerp", [0, 1], hub, dimension=3)([2])
    with pytest.raises(core.InterpolationError, match="Expected `method` to be one of 'sclerp', 'slerp'"):
        rigid.TransformInterpolator("squad", [0, 1], hub, dimension=3)


# Blending


def _twist(angle: float) -> np.ndarray:
    """Two bones: the identity, and a turn by ``angle`` about the x axis."""
    return np.array([[1.0, 0, 0, 0, 0, 0, 0], [np.cos(angle / 2), np.sin(angle / 2), 0, 0, 0, 0, 0]])


def test_dlb_of_turns_about_one_axis_is_their_nlerp() -> None:
    """Blending the identity and a turn by a about x turns by 2 atan2(w1 sin(a/2), w0 + w1 cos(a/2)) about x."""
    weights = rigid.check_blend_weights(np.array([[1, 0], [3, 1], [1, 1], [1, 3], [0, 1]]), 2)
    for angle in (np.pi / 2, 3 * np.pi / 4, np.pi):
        blended = rigid.blend_dlb(_twist(angle), weights, 3)
        turned = Rotation.from_quat(blended[:, :4], scalar_first=True).as_rotvec()
        w0, w1 = weights.T
        expected = 2 * np.arctan2(w1 * np.sin(angle / 2), w0 + w1 * np.cos(angle / 2))
        assert np.abs(turned[:, 0] - expected).max() <= 1e-15
        assert np.abs(turned[:, 1:]).max() <= 1e-15 and np.abs(blended[:, 4:]).max() <= 1e-15


def test_dlb_flips_every_bone_into_the_pivots_hemisphere() -> None:
    bones = _random_hub(6, 5)
    weights = rigid.check_blend_weights(np.random.default_rng(7).random((20, 5)), 5)
    flipped = bones * np.array([-1, -1, -1, -1, 1, 1, 1])
    assert (
        np.abs(_matrices(rigid.blend_dlb(bones, weights, 3)) - _matrices(rigid.blend_dlb(flipped, weights, 3))).max()
        <= 1e-13
    )
    one_bone = rigid.blend_dlb(bones, np.eye(5), 3)
    assert np.abs(_matrices(one_bone) - _matrices(bones)).max() <= 1e-14


def _hamilton(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    pw, pv, qw, qv = p[0], p[1:], q[0], q[1:]
    return np.r_[pw * qw - pv @ qv, pw * qv + qw * pv + np.cross(pv, qv)]


def test_dlb_is_kavans_formula_row_by_row() -> None:
    """A plain reference, one row at a time: the signed weighted sum of dual quaternions, divided by |real|."""
    bones = _random_hub(8, 4)
    weights = rigid.check_blend_weights(np.random.default_rng(9).random((10, 4)), 4)
    ours = rigid.blend_dlb(bones, weights, 3)
    conjugate = np.array([1.0, -1, -1, -1])
    dqs = [np.r_[k[:4], 0.5 * _hamilton(np.r_[0, k[4:]], k[:4])] for k in bones]
    for row, mine in zip(weights, ours, strict=True):
        pivot = dqs[int(np.argmax(row))]
        total = sum(w * (dq if dq[:4] @ pivot[:4] >= 0 else -dq) for w, dq in zip(row, dqs, strict=True))
        real, dual = total[:4] / np.linalg.norm(total[:4]), total[4:] / np.linalg.norm(total[:4])
        assert np.abs(mine[:4] - real).max() <= 1e-14
        assert np.abs(mine[4:] - 2 * _hamilton(dual, real * conjugate)[1:]).max() <= 1e-13


def test_linear_blend_is_the_weighted_matrix_sum_with_its_determinant() -> None:
    weights = rigid.check_blend_weights(np.array([[1, 1], [1, 0]]), 2)
    matrices, det, defect = rigid.blend_linear(_twist(np.pi), weights, 3)
    assert np.abs(matrices[0] - np.diag([1.0, 0, 0, 1])).max() <= 1e-15  # the candy wrapper: y and z collapse
    assert det[0] == pytest.approx(0, abs=1e-15) and det[1] == pytest.approx(1)
    assert defect[0] == pytest.approx(np.sqrt(2)) and defect[1] == pytest.approx(0, abs=1e-15)
    points = np.array([[0.0, 1, 1], [0, 1, 1]])
    assert np.abs(rigid.skin_linear(matrices, points) - [[0, 0, 0], [0, 1, 1]]).max() <= 1e-15


def test_blend_weights_are_checked_and_scaled_as_the_mean_does() -> None:
    assert rigid.check_blend_weights([[1e308, 1e308], [1e-320, 0]], 2).tolist() == [[0.5, 0.5], [1.0, 0.0]]
    with pytest.raises(core.InvalidRotationError, match="Expected non-negative weights, got -1") as caught:
        rigid.check_blend_weights([[1, 0], [0, -1]], 2)
    assert caught.value.field == "weights" and caught.value.index == 1
    with pytest.raises(core.InvalidRotationError, match="all zero"):
        rigid.check_blend_weights([[0, 0]], 2)
    with pytest.raises(core.ShapeError, match=r"shape \(3,\) or \(N, 3\)"):
        rigid.check_blend_weights([[1, 0]], 3)
    with pytest.raises(core.NonFiniteError):
        rigid.check_blend_weights([[1, np.nan]], 2)


def twisted_cylinder_volumes(angle: float, rings: int = 81, sides: int = 64) -> tuple[float, float, float]:
    """Volumes of a closed cylinder (radius 1, x from 0 to 4) before and after skinning on two bones.

    Bone 0 is the identity, bone 1 a turn by ``angle`` about the cylinder's axis; bone 1's weight rises
    smoothly from 0 at x = 1 to 1 at x = 3. Returns (rest, linear blend, DLB) volumes, by the divergence
    theorem over the closed triangle mesh.
    """
    x = np.linspace(0, 4, rings)
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.stack(np.broadcast_arrays(x[:, None], np.cos(a)[None, :], np.sin(a)[None, :]), axis=-1).reshape(-1, 3)
    points = np.concatenate([ring, [[0, 0, 0], [4, 0, 0]]])
    s = np.clip((points[:, 0] - 1) / 2, 0, 1)
    w1 = s * s * (3 - 2 * s)
    weights = rigid.check_blend_weights(np.stack([1 - w1 + 1e-300, w1], axis=1), 2)
    bones = _twist(angle)
    triangles = _cylinder_triangles(rings, sides)
    matrices, _, _ = rigid.blend_linear(bones, weights, 3)
    linear = rigid.skin_linear(matrices, points)
    dlb, _ = rigid.apply_transforms(rigid.blend_dlb(bones, weights, 3), 3, points)
    return tuple(_volume(p, triangles) for p in (points, linear, dlb))  # type: ignore[return-value]


def _cylinder_triangles(rings: int, sides: int) -> np.ndarray:
    i, j = np.meshgrid(np.arange(rings - 1), np.arange(sides), indexing="ij")
    a, b = i * sides + j, i * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    side = np.concatenate([np.stack([a, b, c], -1), np.stack([b, d, c], -1)]).reshape(-1, 3)
    first, last = rings * sides, rings * sides + 1
    k = np.arange(sides)
    caps = [np.stack([np.full(sides, first), (k + 1) % sides, k], -1)]
    top = (rings - 1) * sides
    caps.append(np.stack([np.full(sides, last), top + k, top + (k + 1) % sides], -1))
    return np.concatenate([side, *caps])


def _volume(points: np.ndarray, triangles: np.ndarray) -> float:
    p = points[triangles]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6)


def test_dlb_keeps_the_volume_of_a_twisted_cylinder_that_linear_blending_collapses() -> None:
    rest, linear, dlb = twisted_cylinder_volumes(np.pi)
    assert rest == pytest.approx(4 * np.pi, rel=2e-3)  # the 64-gon's area is 0.16 % below the circle's
    # each cross-section only turns under DLB; the mesh's triangles between turned rings shear a little
    assert dlb == pytest.approx(rest, rel=1e-3)
    assert linear < 0.75 * rest
    losses = [1 - twisted_cylinder_volumes(a)[1] / rest for a in np.radians([90, 135, 180])]
    assert losses == sorted(losses) and losses[0] > 0.05


def test_a_translation_distance_beyond_the_float_range_is_inf_without_a_warning() -> None:
    # Finite translations 1.5e308 and -1.5e308 are 3e308 apart: inf, for the caller to refuse, and the row beside
    # it keeps its length. (warnings are errors in the tests: an overflow warning fails this.)
    identity = [1.0, 0.0, 0.0, 0.0]
    a = np.array([identity + [1.5e308, 0.0, 0.0], identity + [1.0, 2.0, 2.0]])
    b = np.array([identity + [-1.5e308, 0.0, 0.0], identity + [0.0, 0.0, 0.0]])
    angle, length = rigid.distance_transforms(a, b, 3)
    assert length.tolist() == [np.inf, 3.0] and angle.tolist() == [0.0, 0.0]
