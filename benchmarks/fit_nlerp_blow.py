"""Fit the constants of our nlerp_blow correction and print its error table.

Blow's correction samples nlerp at ``s' = s + k s (s - 1)(2 s - 1)``, which
keeps ``s = 0, 1/2, 1`` fixed. Here ``k = u (1/3 + B1 u + B2 u^2)`` with
``u = 1 - cos(alpha)``, ``alpha`` the angle between the two unit quaternions
(half the rotation angle). The 1/3 is the small-angle optimum (see
docs/interpolation.md); B1 and B2 minimise, over rotation angles in
(0, 180] degrees, the worst ratio of our error to the error of the best k
for that angle.

The error is the worst angle (rad) between the corrected nlerp and slerp as
rotations, over s in [0, 1]. nlerp from p to q at parameter s lies at the
angle ``atan2(s sin(alpha), 1 - s + s cos(alpha))`` from p along the same
great circle as slerp, so the error is ``2 |that - s alpha|`` (twice: a
quaternion angle is half a rotation angle). The table's "ours" column is
measured on the real interpolators (core.make_interpolator) instead, and the
script checks that both agree.

Run (about 20 s, needs scipy)::

    python benchmarks/fit_nlerp_blow.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize, minimize_scalar

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core._quaternion import quaternion_distance
from core.interpolate import BLOW_B1, BLOW_B2, BLOW_PUBLISHED, blow_coefficient, make_interpolator

S = np.linspace(0.0, 0.5, 4001)  # the error is symmetric about s = 1/2
WIGGLE = S * (S - 1) * (2 * S - 1)


def errors(alpha: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Worst rotation-angle error (rad) over s of nlerp at s' = s + k w(s), for each alpha (half angle)."""
    alpha = np.asarray(alpha, dtype=float)[:, None]
    corrected = S + np.asarray(k, dtype=float)[:, None] * WIGGLE
    along = np.arctan2(corrected * np.sin(alpha), 1 - corrected + corrected * np.cos(alpha))
    return 2 * np.max(np.abs(along - S * alpha), axis=1)


def best_k(alpha: float) -> float:
    return minimize_scalar(
        lambda k: errors([alpha], [k])[0], bounds=(-0.5, 2.5), method="bounded", options={"xatol": 1e-13}
    ).x


def ours(u: np.ndarray, b1: float, b2: float) -> np.ndarray:
    return u * (1 / 3 + u * (b1 + u * b2))


def blow(alpha: np.ndarray) -> np.ndarray:
    attenuation, slope = BLOW_PUBLISHED
    return slope * (1 - attenuation * np.cos(alpha)) ** 2


def fit() -> tuple[float, float]:
    degrees = np.linspace(0.5, 180, 360)
    alpha = np.deg2rad(degrees) / 2
    optimum = errors(alpha, np.array([best_k(a) for a in alpha]))
    u = 1 - np.cos(alpha)

    def worst_ratio(p):
        return np.max(errors(alpha, ours(u, *p)) / optimum)

    start = np.linalg.lstsq(np.stack([u, u * u], 1), np.array([best_k(a) for a in alpha]) / u - 1 / 3, rcond=None)[0]
    result = minimize(
        worst_ratio, start, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 20000}
    )
    print(f"fitted B1 = {result.x[0]:.8f}, B2 = {result.x[1]:.8f}; worst error / per-angle optimum = {result.fun:.4f}")
    print(f"module B1 = {BLOW_B1}, B2 = {BLOW_B2}; worst ratio = {worst_ratio((BLOW_B1, BLOW_B2)):.4f}")
    return result.x[0], result.x[1]


def measured(rotation_degrees: float, method: str, samples: np.ndarray) -> float:
    """Worst angle (rad) between ``method`` and slerp for 3D keys ``rotation_degrees`` apart about a tilted axis."""
    axis = np.array([1.0, 2.0, 2.0]) / 3
    half = np.deg2rad(rotation_degrees) / 2
    keys = np.array([[1.0, 0, 0, 0], [np.cos(half), *(np.sin(half) * axis)]])
    times = [0.0, 1.0]
    got = make_interpolator(method, times, keys, dimension=3)(samples)
    want = make_interpolator("slerp", times, keys, dimension=3)(samples)
    return float(quaternion_distance(got, want).max())


def table() -> None:
    samples = np.linspace(0, 1, 2001)
    rows = [1, 5, 10, 15, 20, 30, 45, 60, 90, 120, 150, 180]
    print()
    print("| keys apart | nlerp | Blow's constants | ours | best k per angle | ours / best |")
    print("|---:|---:|---:|---:|---:|---:|")
    for degrees in rows:
        alpha = np.deg2rad(degrees) / 2
        plain = measured(degrees, "nlerp", samples)
        mine = measured(degrees, "nlerp_blow", samples)
        model = errors([alpha], blow_coefficient(np.array([1 - np.cos(alpha)])))[0]
        if abs(model - mine) > 1e-3 * mine + 1e-12:
            raise SystemExit(f"analytic and measured errors disagree at {degrees} deg: {model} vs {mine}")
        best = errors([alpha], [best_k(alpha)])[0]
        print(
            f"| {degrees} deg | {plain:.2e} | {errors([alpha], blow(np.array([alpha])))[0]:.2e} | {mine:.2e} "
            f"| {best:.2e} | {mine / best:.3f} |"
        )
    dense = np.linspace(0.5, 180, 360)
    worst = {limit: max(measured(d, "nlerp_blow", samples) for d in dense if d <= limit) for limit in (30, 90, 180)}
    never_worse = all(measured(d, "nlerp_blow", samples) <= measured(d, "nlerp", samples) for d in dense)
    print()
    print(
        f"worst over 0.5..30 deg: {worst[30]:.3e} rad; 0.5..90 deg: {worst[90]:.3e} rad; "
        f"0.5..180 deg: {worst[180]:.3e} rad; never worse than nlerp on the 0.5-deg grid: {never_worse}"
    )
    # alpha beyond 90 degrees: 2D keys more than 90 degrees apart (complex numbers: alpha is the whole
    # angle), or 3D keys more than 180 degrees apart with path='direct'
    alpha = np.deg2rad(np.linspace(90.5, 179.5, 179))
    mine = errors(alpha, blow_coefficient(1 - np.cos(alpha)))
    plain = errors(alpha, np.zeros_like(alpha))
    print(
        f"alpha in 90.5..179.5 deg (2D keys over 90 deg apart, or 3D path='direct' over 180 deg): "
        f"worst ratio ours / nlerp = {np.max(mine / plain):.3f}"
    )


if __name__ == "__main__":
    fit()
    table()
