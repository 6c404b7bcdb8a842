"""slerp and the great-circle primitives the other methods build on.

``slerp`` is the piecewise geodesic, at constant angular speed within each
segment. Each segment is stored as ``key`` and a unit vector ``u``
orthogonal to it in the plane of the next key, and evaluated as
``cos(s alpha) key + sin(s alpha) u``: there is no ``sin(alpha)``
denominator, and ``alpha`` comes from ``atan2`` of the chords, so keys
1e-12 apart are exact.

In 2D the same arcs run on the unit circle: ``u`` is the key turned by +90
degrees and ``alpha`` the wrapped angle difference.
"""

from __future__ import annotations

import numpy as np

from .. import _native
from .._arrays import row_norms
from ._base import Interpolator, _locate, _take


# Rows here are of unit scale (chords and logarithms of unit vectors): the plain norm cannot overflow,
# what underflows is zero for every purpose, and exact zero rows (equal keys, held poses) are common.
def _unit_scale_norms(rows: np.ndarray) -> np.ndarray:
    return row_norms(rows, rescale=False)


def quaternion_log(q: np.ndarray) -> np.ndarray:
    """Logarithm of unit quaternions (N, 4): ``phi n`` with ``q = (cos phi, sin phi n)``.

    ``phi = atan2(|v|, w)`` lies in [0, pi], accurate at every angle. The
    result is half the rotation vector. Assumes ``q != (-1, 0, 0, 0)``, whose
    logarithm (a full turn about any axis) is undefined; callers refuse it.
    """
    v = q[:, 1:]
    s = _unit_scale_norms(v)
    phi = np.arctan2(s, q[:, 0])
    scale = np.divide(phi, s, out=np.ones_like(s), where=s > 0)
    log: np.ndarray = v * scale[:, None]
    return log


def quaternion_exp(v: np.ndarray) -> np.ndarray:
    """Exponential of pure quaternions ``v`` (N, 3): ``(cos |v|, sin|v| v/|v|)``, unit (N, 4)."""
    n = _unit_scale_norms(v)
    scale = np.divide(np.sin(n), n, out=np.ones_like(n), where=n > 0)
    return np.concatenate([np.cos(n)[:, None], v * scale[:, None]], axis=1)


def _orthogonal_direction(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For unit rows ``p``, ``q`` (N, D): the angle between them and the unit ``u`` with ``q = cos a p + sin a u``.

    ``a = 2 atan2(|q - p|, |q + p|)`` in [0, pi] is accurate at every angle.
    ``u`` is ``q - (p.q) p`` normalised, computed from whichever of ``q - p``
    and ``q + p`` is the smaller, so that it carries no rounding of ``p.q``;
    where ``q == p`` it is zero (and unused, as ``sin 0 = 0``). Where ``q ==
    -p`` the direction is undefined; callers refuse that before.
    """
    difference = q - p
    total = q + p
    angle = 2 * np.arctan2(_unit_scale_norms(difference), _unit_scale_norms(total))
    base = np.where((np.einsum("ij,ij->i", p, q) >= 0)[:, None], difference, total)
    u = base - np.einsum("ij,ij->i", base, p)[:, None] * p
    n = _unit_scale_norms(u)
    u /= np.where(n > 0, n, 1.0)[:, None]
    return u, angle


def _arc(p: np.ndarray, u: np.ndarray, angle: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Points ``cos(f a) p + sin(f a) u`` of great circles; rows broadcast (1 or N)."""
    theta = fraction * angle
    out: np.ndarray = np.cos(theta)[:, None] * p
    out += np.sin(theta)[:, None] * u
    return out


def slerp_rows(p: np.ndarray, q: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Row-wise slerp of unit vectors ``p``, ``q`` (N, D) at ``fraction`` (N,), along the direct great circle.

    No sign is flipped: the arc is the one of angle ``acos(p.q)`` in [0, pi].
    Works for quaternions (D = 4) and any other unit vectors. ``p`` must not
    be ``-q`` (the great circle is then undefined).
    """
    u, angle = _orthogonal_direction(p, q)
    return _arc(p, u, angle, fraction)


def _quarter_turn(z: np.ndarray) -> np.ndarray:
    """``i z``: the complex rows (N, 2) turned by +90 degrees."""
    return np.stack([-z[:, 1], z[:, 0]], axis=1)


def _wrapped_steps(z: np.ndarray) -> np.ndarray:
    """Angles in (-pi, pi] from each unit complex row of ``z`` (K, 2) to the next: (K - 1,)."""
    a, b = z[:-1], z[1:]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    step = np.arctan2(cross, dot)
    return np.where(step <= -np.pi, np.pi, step)


class _Slerp(Interpolator):
    method = "slerp"
    _one_pass = True  # with the C kernels: rs_arc, from the sample times to the points

    def _prepare(self) -> None:
        """Per segment: start key, unit direction ``u`` and angle, so that the slerp is ``_arc``."""
        if self.dimension == 2:
            start = self.keys[:-1]
            self._start, self._direction, self._angle = start, _quarter_turn(start), _wrapped_steps(self.keys)
            return
        self._refuse_opposite_direct()
        u, angle = _orthogonal_direction(self.keys[:-1], self.keys[1:])
        self._start, self._direction, self._angle = self.keys[:-1], u, angle

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        if _native.KERNELS == "c":  # one pass: no segments, fractions, gathered rows, cosines or sines as arrays
            return _native.arc(self._start, self._direction, np.atleast_1d(self._angle), self.times, t)
        index, fraction = _locate(self.times, t)
        return _arc(_take(self._start, index), _take(self._direction, index), _take(self._angle, index), fraction)
