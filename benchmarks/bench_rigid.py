"""Benchmark: rigid transforms at N = 1,000,000, ours (``core.rigid``) against scipy's ``RigidTransform``.

For each operation both share, times one call on each side (best of several repeats, inputs built
beforehand, each side in its own representation: our hub rows, scipy's transform objects) and prints a
Markdown table of the times, their ratio and the largest difference between the two results. Then the
candy-wrapper figure: the volume of a twisted cylinder on two bones, skinned by linear blending and by DLB,
at 90, 135 and 180 degrees of twist.

    python benchmarks/bench_rigid.py
"""

from __future__ import annotations

import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import scipy
from scipy.spatial.transform import RigidTransform, Rotation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import core
from core import rigid

N = 1_000_000
REPEATS = 5
MATRIX = rigid.transform_spec("transform_matrix")
DUAL = rigid.transform_spec("dual_quaternion")
EXP = rigid.transform_spec("exp_coords")
POSE = rigid.transform_spec("pose")


def best_of(function: Callable[[], Any]) -> float:
    best = np.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def convert(spec: rigid.TransformSpec, values: dict[str, Any], to: rigid.TransformSpec) -> dict[str, np.ndarray]:
    decoded = rigid.decode_transforms(spec, values)
    return rigid.encode_transforms(decoded.hub, 3, to).values


def _signed(dq: np.ndarray) -> np.ndarray:
    return dq * np.where(dq[:, :1] < 0, -1.0, 1.0)


def cases(
    hub: np.ndarray, other: np.ndarray, points: np.ndarray
) -> list[tuple[str, Callable[[], Any], Callable[[], Any], Callable[[Any, Any], float]]]:
    s = RigidTransform.from_components(hub[:, 4:], Rotation.from_quat(hub[:, :4], scalar_first=True))
    s2 = RigidTransform.from_components(other[:, 4:], Rotation.from_quat(other[:, :4], scalar_first=True))
    m = s.as_matrix()
    dq = s.as_dual_quat(scalar_first=True)
    xi = s.as_exp_coords()
    translation, _ = s.as_components()
    quaternion = s.rotation.as_quat(scalar_first=True)
    pose = {"rotation": {"quaternion": quaternion}, "translation": translation}
    as_matrix = lambda a, b: float(np.abs(a - b).max())  # noqa: E731
    return [
        (
            "matrix -> dual quaternion",
            lambda: convert(MATRIX, {"matrix": m}, DUAL)["dual_quaternion"],
            lambda: RigidTransform.from_matrix(m).as_dual_quat(scalar_first=True),
            lambda a, b: float(np.abs(a - _signed(b)).max()),
        ),
        (
            "dual quaternion -> matrix",
            lambda: convert(DUAL, {"dual_quaternion": dq}, MATRIX)["matrix"],
            lambda: RigidTransform.from_dual_quat(dq, scalar_first=True).as_matrix(),
            as_matrix,
        ),
        (
            "matrix -> exp coords",
            lambda: convert(MATRIX, {"matrix": m}, EXP)["exp_coords"],
            lambda: RigidTransform.from_matrix(m).as_exp_coords(),
            as_matrix,
        ),
        (
            "exp coords -> matrix",
            lambda: convert(EXP, {"exp_coords": xi}, MATRIX)["matrix"],
            lambda: RigidTransform.from_exp_coords(xi).as_matrix(),
            as_matrix,
        ),
        (
            "pose (quaternion, translation) -> matrix",
            lambda: convert(POSE, pose, MATRIX)["matrix"],
            lambda: RigidTransform.from_components(
                translation, Rotation.from_quat(quaternion, scalar_first=True)
            ).as_matrix(),
            as_matrix,
        ),
        (
            "matrix -> pose (quaternion, translation)",
            lambda: convert(MATRIX, {"matrix": m}, POSE)["translation"],
            lambda: RigidTransform.from_matrix(m).as_components()[0],
            as_matrix,
        ),
        (
            "compose (hub / objects)",
            lambda: rigid.compose_transforms([hub, other], 3),
            lambda: s2 * s,
            lambda a, b: as_matrix(rigid.encode_transforms(a, 3, MATRIX).values["matrix"], b.as_matrix()),
        ),
        (
            "inverse (hub / objects)",
            lambda: rigid.inverse_transforms(hub, 3),
            lambda: s.inv(),
            lambda a, b: as_matrix(rigid.encode_transforms(a, 3, MATRIX).values["matrix"], b.as_matrix()),
        ),
        ("apply to points", lambda: rigid.apply_transforms(hub, 3, points)[0], lambda: s.apply(points), as_matrix),
        (
            "mean",
            lambda: rigid.mean_transforms(hub, 3),
            lambda: s.mean(),
            lambda a, b: as_matrix(rigid.encode_transforms(a, 3, MATRIX).values["matrix"][0], b.as_matrix()),
        ),
    ]


def speed_table() -> list[str]:
    rng = np.random.default_rng(2026)
    hub = np.concatenate([core.random_quaternions(N, 1), rng.normal(scale=3.0, size=(N, 3))], axis=1)
    other = np.concatenate([core.random_quaternions(N, 2), rng.normal(scale=3.0, size=(N, 3))], axis=1)
    points = rng.normal(scale=5.0, size=(N, 3))
    lines = [
        f"N = {N:,}, best of {REPEATS}; numpy {np.__version__}, scipy {scipy.__version__}, kernels {core.KERNELS}, "
        f"{platform.processor() or platform.machine()}",
        "",
        "| Operation | ours (ms) | scipy (ms) | scipy / ours | max difference |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, ours, theirs, difference in cases(hub, other, points):
        error = difference(ours(), theirs())
        t_ours, t_theirs = best_of(ours), best_of(theirs)
        lines.append(f"| {name} | {t_ours * 1e3:.0f} | {t_theirs * 1e3:.0f} | {t_theirs / t_ours:.2f} | {error:.1e} |")
    return lines


def _triangles(rings: int, sides: int) -> np.ndarray:
    """The closed triangle mesh of the cylinder's rings, outward facing, with a fan on each cap."""
    i, j = np.meshgrid(np.arange(rings - 1), np.arange(sides), indexing="ij")
    a, b = i * sides + j, i * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    side = np.concatenate([np.stack([a, b, c], -1), np.stack([b, d, c], -1)]).reshape(-1, 3)
    k, top = np.arange(sides), (rings - 1) * sides
    first = np.stack([np.full(sides, rings * sides), (k + 1) % sides, k], -1)
    last = np.stack([np.full(sides, rings * sides + 1), top + k, top + (k + 1) % sides], -1)
    return np.concatenate([side, first, last])


def _volume(points: np.ndarray, triangles: np.ndarray) -> float:
    p = points[triangles]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6)


def twisted_cylinder(angle: float, rings: int = 161, sides: int = 128) -> tuple[float, float, float]:
    """(rest, linear, DLB) volumes of a cylinder of radius 1 from x = 0 to 4 on two bones: the identity, and a
    turn by ``angle`` about the axis; bone 1's weight rises smoothly (smoothstep) from x = 1 to x = 3."""
    x = np.linspace(0, 4, rings)
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.stack(np.broadcast_arrays(x[:, None], np.cos(a)[None, :], np.sin(a)[None, :]), axis=-1).reshape(-1, 3)
    points = np.concatenate([ring, [[0, 0, 0], [4, 0, 0]]])
    s = np.clip((points[:, 0] - 1) / 2, 0, 1)
    w1 = s * s * (3 - 2 * s)
    weights = rigid.check_blend_weights(np.stack([1 - w1, w1], axis=1), 2)
    bones = np.array([[1.0, 0, 0, 0, 0, 0, 0], [np.cos(angle / 2), np.sin(angle / 2), 0, 0, 0, 0, 0]])
    matrices, _, _ = rigid.blend_linear(bones, weights, 3)
    linear = rigid.skin_linear(matrices, points)
    dlb, _ = rigid.apply_transforms(rigid.blend_dlb(bones, weights, 3), 3, points)
    triangles = _triangles(rings, sides)
    rest = _volume(points, triangles)
    return rest, _volume(linear, triangles), _volume(dlb, triangles)


def volume_table() -> list[str]:
    lines = [
        "Twisted cylinder (radius 1, length 4, the twist spread over its middle half), volume after skinning "
        "as a fraction of the rest volume:",
        "",
        "| Twist | linear blending | DLB | linear, the twisted middle half alone | smallest cross-section, linear |",
        "|---:|---:|---:|---:|---:|",
    ]
    for degrees in (90, 135, 180):
        rest, linear, dlb = twisted_cylinder(np.radians(degrees))
        # halfway, the linear blend is (I + R) / 2, which scales the cross-section by cos^2(angle / 2)
        lines.append(
            f"| {degrees}° | {linear / rest:.4f} | {dlb / rest:.5f} | {1 - 2 * (1 - linear / rest):.4f} | "
            f"{np.cos(np.radians(degrees) / 2) ** 2:.3f} |"
        )
    return lines


def main() -> None:
    print("\n".join([*speed_table(), "", *volume_table()]))


if __name__ == "__main__":
    main()
