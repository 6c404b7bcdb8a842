"""Sampled interpolation of 2D and 3D rotations between keyframes.

Conventions
-----------
* An interpolator is built once from keyframe ``times`` (shape (K,), finite,
  strictly increasing, K >= 2) and hub ``keys``: unit quaternions
  ``(w, x, y, z)`` of shape (K, 4) in 3D, unit complex numbers
  ``(cos theta, sin theta)`` of shape (K, 2) in 2D. Building validates the
  times and precomputes everything per segment; calling it with sample times
  (shape (M,), each within ``[times[0], times[-1]]``, both ends included)
  returns unit hub rows of shape (M, 4) or (M, 2). Output signs are not
  canonicalised. The keys are trusted to be unit (validated at the edge by the
  format decoders); only their shape and finiteness are checked here.
* ``path='shortest'`` (default) flips each quaternion into the hemisphere of
  the (already flipped) key before it, so that every segment turns by at most
  180 degrees. ``path='direct'`` keeps the signs as given, so a segment whose
  quaternions have a negative dot product turns the long way round (by more
  than 180 degrees). In 2D the hub, a unit complex number, has no double
  cover: each key is exactly one rotation, so both paths are the same and
  every segment turns by the wrapped angle difference in (-pi, pi] (keys
  exactly 180 degrees apart turn counter-clockwise).
* Angles between keys: ``alpha`` is the angle between the two unit vectors
  being interpolated, so for quaternions it is half the rotation angle, for
  complex numbers the whole rotation angle.

Methods (:data:`METHODS`)
-------------------------
``slerp``
    Piecewise geodesic, constant angular speed within each segment. Each
    segment is stored as ``key`` and a unit vector ``u`` orthogonal to it in
    the plane of the next key, and evaluated as ``cos(s alpha) key +
    sin(s alpha) u``: there is no ``sin(alpha)`` denominator, and ``alpha``
    comes from ``atan2`` of the chords, so keys 1e-12 apart are exact.
``nlerp``
    Normalised linear interpolation, piecewise. In 2D it lerps the full-angle
    complex numbers, as the source talk does, so keys exactly 180 degrees
    apart are refused (the lerp passes through zero), as are opposite
    quaternions with ``path='direct'``.
``nlerp_blow``
    nlerp at a corrected parameter ``s' = s + k s (s - 1)(2 s - 1)`` (Blow,
    "Hacking Quaternions", 2002) with ``k = u (1/3 + B1 u + B2 u^2)``,
    ``u = 1 - cos(alpha)``. The 1/3 is the small-angle limit (derived in
    docs/interpolation.md); B1, B2 are fitted by benchmarks/fit_nlerp_blow.py.
``lerp``
    Component-wise in the keyframes' own format: see :func:`lerp_values`.
    It cannot work on hub rotations, so :func:`make_interpolator` refuses it.
``squad``
    Shoemake's spherical quadrangle ``slerp(slerp(q_i, q_i+1, s),
    slerp(a_i, a_i+1, s), 2 s (1 - s))``. The inner control points are
    ``a_i = q_i exp(T_i)`` with ``T_i = -(h_i-1 L_i - h_i L_i-1) /
    (2 (h_i-1 + h_i))``, ``L_i = log(q_i* q_i+1)``, ``h_i`` the segment
    durations, which makes the angular velocity at key i from both sides
    ``(L_i-1 + L_i) / (h_i-1 + h_i)``: C1 in time for uneven times. With even
    times it is Shoemake's ``-(L_i - L_i-1) / 4``. The end keys have
    ``a = q``, so two keys give slerp.
``spline``
    The C2 cubic rotation spline of scipy's ``RotationSpline``: on each
    segment the rotation vector of ``q_i* q(t)`` is a cubic in time; the
    angular rates at the inner keys make the angular acceleration continuous
    and solve a block tridiagonal system (by cyclic reduction) inside a
    fixed-point iteration for its non-linear term; the end rates are those of
    the end segments. In 2D this is a cubic spline in the unwrapped angle with
    the same end condition (the end slopes are those of the end segments), so
    a 2D spline equals the 3D spline of the same rotations about z.
``bezier``
    De Casteljau's construction with slerp, the keys being the control points
    (after the ``path`` flips). The curve passes through the first and the
    last key only; the sample times map ``times[0]`` to 0 and ``times[-1]``
    to 1, the inner keyframe times only order the control points. Each sample
    costs K (K - 1) / 2 slerps, so at most :data:`BEZIER_MAX_KEYFRAMES` keys.
    In 2D it is the Bezier curve of the unwrapped angles.

In 2D, ``slerp``, ``squad``, ``spline`` and ``bezier`` equal their 3D versions
applied to the same rotations about z.

Tolerances
----------
``DEGENERATE_TOLERANCE`` (1e-9): a lerp whose length (the norm of the lerped
vector, or a Gram-Schmidt residual of a lerped matrix) is at most this is
refused. It is within 1e-9 of the point where the interpolation is undefined,
and its normalised direction would carry an error above 1e-7 rad.
"""

from __future__ import annotations

import numpy as np

from ._arrays import wrap_angle
from ._errors import InterpolationError
from ._quaternion import quaternion_conjugate, quaternion_multiply

#: Interpolation methods, in the order the catalogue lists them.
METHODS = ("slerp", "nlerp", "nlerp_blow", "lerp", "squad", "spline", "bezier")

#: The methods :func:`make_interpolator` builds (every method but ``lerp``).
HUB_METHODS = tuple(m for m in METHODS if m != "lerp")

PATHS = ("shortest", "direct")

#: Formats :func:`lerp_values` accepts, with the trailing shape of one value.
LERP_SHAPES = {
    "angle_2d": (),
    "complex_2d": (2,),
    "spinor_2d": (2,),
    "matrix_2d": (2, 2),
    "quaternion": (4,),
    "matrix": (3, 3),
    "euler": (3,),
    "axis_angle": (4,),
    "rotation_vector": (3,),
    "mrp": (3,),
}
LERP_FORMATS = tuple(LERP_SHAPES)

#: Refuse lerps that come within this length of zero (see the module docstring).
DEGENERATE_TOLERANCE = 1e-9

# Samples evaluated per pass by every interpolator: their temporaries (a few
# arrays of _CHUNK rows) stay in cache, and memory stays bounded.
_CHUNK = 1 << 16

#: Bezier control points at most (each sample costs K (K - 1) / 2 slerps).
BEZIER_MAX_KEYFRAMES = 64

#: Blow's correction ``k = u (1/3 + B1 u + B2 u^2)``, ``u = 1 - cos(alpha)``;
#: fitted by benchmarks/fit_nlerp_blow.py (minimax of the error relative to the
#: best k for each angle, rotation angles in (0, 180] degrees).
BLOW_B1 = 0.09029078
BLOW_B2 = 0.04184894

#: Blow's published constants, ``k = 0.5855064 (1 - 0.8228677 cos(alpha))^2``
#: (kept for the comparison in the docs and tests).
BLOW_PUBLISHED = (0.8228677, 0.5855064)

# scipy's RotationSpline stopping rule for the fixed-point iteration of the
# angular rates, kept so that both stop after the same iterations.
_SPLINE_MAX_ITERATIONS = 10
_SPLINE_TOLERANCE = 1e-9

# Below this angle (rad) the spline's coefficient functions use their Taylor
# series (seven terms: truncation below 1e-16 relative); above it, the closed
# forms lose at most ~1e-12 to cancellation (scipy switches at 1e-4, where
# the closed forms have lost most of their digits).
_SERIES_BELOW = 0.3


def _number(x: float) -> str:
    """Shortest text of a float: 1.0 -> '1', 0.25 -> '0.25'."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def _norms(rows: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", rows, rows))


# ---------------------------------------------------------------------------
# Primitives on unit vectors and quaternions
# ---------------------------------------------------------------------------

def quaternion_log(q: np.ndarray) -> np.ndarray:
    """Logarithm of unit quaternions (N, 4): ``phi n`` with ``q = (cos phi, sin phi n)``.

    ``phi = atan2(|v|, w)`` lies in [0, pi], accurate at every angle. The
    result is half the rotation vector. Assumes ``q != (-1, 0, 0, 0)``, whose
    logarithm (a full turn about any axis) is undefined; callers refuse it.
    """
    v = q[:, 1:]
    s = _norms(v)
    phi = np.arctan2(s, q[:, 0])
    scale = np.divide(phi, s, out=np.ones_like(s), where=s > 0)
    return v * scale[:, None]


def quaternion_exp(v: np.ndarray) -> np.ndarray:
    """Exponential of pure quaternions ``v`` (N, 3): ``(cos |v|, sin|v| v/|v|)``, unit (N, 4)."""
    n = _norms(v)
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
    angle = 2 * np.arctan2(_norms(difference), _norms(total))
    base = np.where((np.einsum("ij,ij->i", p, q) >= 0)[:, None], difference, total)
    u = base - np.einsum("ij,ij->i", base, p)[:, None] * p
    n = _norms(u)
    u /= np.where(n > 0, n, 1.0)[:, None]
    return u, angle


def _arc(p: np.ndarray, u: np.ndarray, angle: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Points ``cos(f a) p + sin(f a) u`` of great circles; rows broadcast (1 or N)."""
    theta = fraction * angle
    out = np.cos(theta)[:, None] * p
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


def _hamilton(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``p q`` for quaternion rows (N or 1, 4), one column at a time.

    The per-sample twin of :func:`quaternion_multiply`, whose single BLAS
    product is slower on a block of samples and shares threads unpredictably
    on a busy machine.
    """
    pw, px, py, pz = (p[:, k] for k in range(4))
    qw, qx, qy, qz = (q[:, k] for k in range(4))
    out = np.empty((max(p.shape[0], q.shape[0]), 4))
    out[:, 0] = pw * qw - px * qx - py * qy - pz * qz
    out[:, 1] = pw * qx + px * qw + py * qz - pz * qy
    out[:, 2] = pw * qy - px * qz + py * qw + pz * qx
    out[:, 3] = pw * qz + px * qy - py * qx + pz * qw
    return out


def _perpendicular(z: np.ndarray) -> np.ndarray:
    """``i z``: the complex rows (N, 2) turned by +90 degrees."""
    return np.stack([-z[:, 1], z[:, 0]], axis=1)


def _wrapped_steps(z: np.ndarray) -> np.ndarray:
    """Angles in (-pi, pi] from each unit complex row of ``z`` (K, 2) to the next: (K - 1,)."""
    a, b = z[:-1], z[1:]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    step = np.arctan2(cross, dot)
    return np.where(step <= -np.pi, np.pi, step)


def _shortest_signs(keys: np.ndarray) -> np.ndarray:
    """Signs (K,) that put each row of ``keys`` in the hemisphere of the (flipped) row before it."""
    dots = np.einsum("ij,ij->i", keys[1:], keys[:-1])
    return np.concatenate([[1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))])


def _horner(coefficients: tuple[float, ...], x: np.ndarray) -> np.ndarray:
    out = np.full_like(x, coefficients[-1])
    for c in coefficients[-2::-1]:  # a loop over the few series terms
        out = out * x + c
    return out


def _series_or_closed(n: np.ndarray, series: tuple[float, ...], closed) -> np.ndarray:
    """``closed(n)`` where ``n >= _SERIES_BELOW``, else the series in ``n^2``."""
    small = n < _SERIES_BELOW
    out = _horner(series, n * n)
    if not small.all():
        big = n[~small]
        out[~small] = closed(big)
    return out


# Taylor coefficients (in n^2) of the spline's coefficient functions of the
# rotation angle n, seven terms each (exact fractions from a series expansion).
_K_RATE_TO_DOT = (1 / 12, 1 / 720, 1 / 30240, 1 / 1209600, 1 / 47900160, 691 / 1307674368000,
                  1 / 74724249600)  # (1 - (n/2) cot(n/2)) / n^2
_K1_DOT_TO_RATE = (1 / 2, -1 / 24, 1 / 720, -1 / 40320, 1 / 3628800, -1 / 479001600,
                   1 / 87178291200)  # (1 - cos n) / n^2
_K2_DOT_TO_RATE = (1 / 6, -1 / 120, 1 / 5040, -1 / 362880, 1 / 39916800, -1 / 6227020800,
                   1 / 1307674368000)  # (n - sin n) / n^3
_K1_ACCELERATION = (1 / 12, -1 / 180, 1 / 6720, -1 / 453600, 1 / 47900160, -1 / 7264857600,
                    1 / 1494484992000)  # (2 (1 - cos n) - n sin n) / n^4
_K2_ACCELERATION = (-1 / 60, 1 / 1260, -1 / 60480, 1 / 4989600, -1 / 622702080, 1 / 108972864000,
                    -1 / 25406244864000)  # (3 sin n - n cos n - 2 n) / n^5


def _one_minus_cos(n):
    return 2 * np.sin(n / 2) ** 2


def _skew(r: np.ndarray) -> np.ndarray:
    s = np.zeros((r.shape[0], 3, 3))
    s[:, 0, 1], s[:, 0, 2], s[:, 1, 2] = -r[:, 2], r[:, 1], -r[:, 0]
    s[:, 1, 0], s[:, 2, 0], s[:, 2, 1] = r[:, 2], -r[:, 1], r[:, 0]
    return s


def _rate_to_rotvec_dot(r: np.ndarray) -> np.ndarray:
    """Matrices (N, 3, 3) mapping the body angular rate at ``exp(r)`` to the derivative of the rotation vector ``r``."""
    n = _norms(r)
    k = _series_or_closed(n, _K_RATE_TO_DOT, lambda m: (1 - 0.5 * m / np.tan(0.5 * m)) / m ** 2)
    s = _skew(r)
    return np.eye(3) + 0.5 * s + k[:, None, None] * (s @ s)


def _rotvec_dot_to_rate(r: np.ndarray) -> np.ndarray:
    """The inverses of :func:`_rate_to_rotvec_dot`: rotation vector derivative to body angular rate."""
    n = _norms(r)
    k1 = _series_or_closed(n, _K1_DOT_TO_RATE, lambda m: _one_minus_cos(m) / m ** 2)
    k2 = _series_or_closed(n, _K2_DOT_TO_RATE, lambda m: (m - np.sin(m)) / m ** 3)
    s = _skew(r)
    return np.eye(3) - k1[:, None, None] * s + k2[:, None, None] * (s @ s)


def _acceleration_nonlinear_term(r: np.ndarray, r_dot: np.ndarray) -> np.ndarray:
    """The part of the angular acceleration quadratic in ``r_dot``: ``(d/dt of the rate matrix) r_dot``."""
    n = _norms(r)
    k1 = _series_or_closed(n, _K1_ACCELERATION, lambda m: (2 * _one_minus_cos(m) - m * np.sin(m)) / m ** 4)
    k2 = _series_or_closed(n, _K2_ACCELERATION, lambda m: (3 * np.sin(m) - m * np.cos(m) - 2 * m) / m ** 5)
    k3 = _series_or_closed(n, _K2_DOT_TO_RATE, lambda m: (m - np.sin(m)) / m ** 3)
    dp = np.einsum("ij,ij->i", r, r_dot)[:, None]
    cp = np.cross(r, r_dot)
    return dp * (k1[:, None] * cp + k2[:, None] * np.cross(r, cp)) + k3[:, None] * np.cross(r_dot, cp)


class _BlockTridiagonal:
    """A block tridiagonal system ``L_i x_i-1 + D_i x_i + U_i x_i+1 = b_i``, factored by block cyclic reduction.

    Blocks have shape (n, m, m) (``L_0`` and ``U_n-1`` are ignored). Each level
    eliminates the odd-numbered unknowns, halving the system, so a solve takes
    about log2(n) vectorised steps instead of a loop over the n blocks. Cyclic
    reduction is stable for block diagonally dominant systems, which the
    spline's are. The factorisation is kept, so each right-hand side costs
    only the sweeps.
    """

    def __init__(self, lower: np.ndarray, diagonal: np.ndarray, upper: np.ndarray):
        self.levels = []
        while diagonal.shape[0] > 1:  # about log2(n) levels
            n = diagonal.shape[0]
            d_odd_inv = np.linalg.inv(diagonal[1::2])
            even = np.arange(0, n, 2)
            has_left = even >= 1
            has_right = even + 1 < n
            zeros = np.zeros((even.shape[0], *diagonal.shape[1:]))
            alpha = zeros.copy()  # L_i D_i-1^-1 for each even i with a left neighbour
            gamma = zeros.copy()  # U_i D_i+1^-1 for each even i with a right neighbour
            alpha[has_left] = lower[even[has_left]] @ d_odd_inv[: has_left.sum()]
            gamma[has_right] = upper[even[has_right]] @ d_odd_inv[: has_right.sum()]
            new_diagonal = diagonal[even].copy()
            new_lower = zeros.copy()
            new_upper = zeros.copy()
            left, right = even[has_left] - 1, even[has_right] + 1
            new_diagonal[has_left] -= alpha[has_left] @ upper[left]
            new_diagonal[has_right] -= gamma[has_right] @ lower[right]
            new_lower[has_left] = -alpha[has_left] @ lower[left]
            new_upper[has_right] = -gamma[has_right] @ upper[right]
            self.levels.append((n, alpha, gamma, has_left, has_right, d_odd_inv, lower[1::2], upper[1::2]))
            lower, diagonal, upper = new_lower, new_diagonal, new_upper
        self.last_inverse = np.linalg.inv(diagonal)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solve for one right-hand side of shape (n, m)."""
        stack = []
        for n, alpha, gamma, has_left, has_right, _, _, _ in self.levels:
            reduced = rhs[0::2].copy()
            reduced[has_left] -= np.einsum("nij,nj->ni", alpha[has_left], rhs[1::2][: has_left.sum()])
            reduced[has_right] -= np.einsum("nij,nj->ni", gamma[has_right], rhs[1::2][: has_right.sum()])
            stack.append(rhs)
            rhs = reduced
        x = np.einsum("nij,nj->ni", self.last_inverse, rhs)
        for (n, _, _, _, _, d_odd_inv, lower_odd, upper_odd), level_rhs in zip(self.levels[::-1], stack[::-1]):
            full = np.empty((n, x.shape[1]))
            full[0::2] = x
            odd_rhs = level_rhs[1::2].copy()
            odd_rhs -= np.einsum("nij,nj->ni", lower_odd, x[: odd_rhs.shape[0]])
            right = x[1:]  # x_j+1 of each odd j, where it exists
            odd_rhs[: right.shape[0]] -= np.einsum("nij,nj->ni", upper_odd[: right.shape[0]], right)
            full[1::2] = np.einsum("nij,nj->ni", d_odd_inv, odd_rhs)
            x = full
        return x


# ---------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------

def _check_keyframe_times(times) -> np.ndarray:
    try:
        t = np.asarray(times, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InterpolationError(f"Expected keyframe times to be numbers, got {type(times).__name__}",
                                 field="keyframes") from exc
    if t.ndim != 1:
        raise InterpolationError(f"Expected keyframe times of shape (K,), got shape {t.shape}", field="keyframes")
    if t.shape[0] < 2:
        raise InterpolationError(f"Expected at least 2 keyframes, got {t.shape[0]}", field="keyframes")
    finite = np.isfinite(t)
    if not finite.all():
        i = int(np.argmax(~finite))
        raise InterpolationError(f"Expected finite keyframe times, got {_number(t[i])} at index {i}",
                                 field="keyframes", index=i)
    rising = t[1:] > t[:-1]
    if not rising.all():
        i = int(np.argmax(~rising)) + 1
        raise InterpolationError(
            f"Expected strictly increasing keyframe times, got {_number(t[i])} after {_number(t[i - 1])} "
            f"at index {i}",
            field="keyframes", index=i,
        )
    return t


def _check_sample_times(t, first: float, last: float) -> np.ndarray:
    try:
        s = np.asarray(t, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InterpolationError(f"Expected times to be numbers, got {type(t).__name__}", field="times") from exc
    if s.ndim == 0:
        s = s.reshape(1)
    if s.ndim != 1:
        raise InterpolationError(f"Expected times of shape (M,), got shape {s.shape}", field="times")
    if s.size == 0:
        return s
    low, high = s.min(), s.max()
    if np.isfinite(low) and np.isfinite(high) and low >= first and high <= last:  # the common case: one pass each
        return s
    finite = np.isfinite(s)
    if not finite.all():
        i = int(np.argmax(~finite))
        raise InterpolationError(f"Expected finite times, got {_number(s[i])} at index {i}", field="times", index=i)
    outside = (s < first) | (s > last)
    i = int(np.argmax(outside))
    raise InterpolationError(
        f"Expected every time in [{_number(first)}, {_number(last)}], got {_number(s[i])} at index {i}",
        field="times", index=i,
    )


def _check_values(values, trailing: tuple[int, ...], count: int, what: str) -> np.ndarray:
    try:
        v = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InterpolationError(f"Expected {what} to be numbers, got {type(values).__name__}",
                                 field="keyframes") from exc
    expected = (count, *trailing)
    if v.shape != expected:
        raise InterpolationError(f"Expected {what} of shape {expected} (one per keyframe time), got {v.shape}",
                                 field="keyframes")
    finite = np.isfinite(v.reshape(count, -1)).all(axis=1)
    if not finite.all():
        i = int(np.argmax(~finite))
        raise InterpolationError(f"Expected finite {what}, got non-finite values at keyframe {i}",
                                 field="keyframes", index=i)
    return v


def _check_path(path: str) -> str:
    if path not in PATHS:
        raise InterpolationError(f"Expected `path` to be one of 'shortest', 'direct', got {path!r}", field="path")
    return path


def _locate(times: np.ndarray, t: np.ndarray):
    """Segment index (or None when there is one segment) and fraction in [0, 1] of each sample time."""
    if times.shape[0] == 2:
        return None, (t - times[0]) / (times[1] - times[0])
    index = np.searchsorted(times, t, side="right") - 1
    np.clip(index, 0, times.shape[0] - 2, out=index)
    start = times[index]
    return index, (t - start) / (times[index + 1] - start)


def _take(rows: np.ndarray, index):
    return rows[:1] if index is None else rows[index]


def _refuse_opposite(keys: np.ndarray, times: np.ndarray, expected: str, got: str) -> None:
    """Refuse consecutive opposite keys (chord ``|k_i + k_i+1|`` at most DEGENERATE_TOLERANCE).

    The lerp between them passes through zero at the segment's midpoint, which
    the message names. ``got`` may use ``{i}`` and ``{j}`` for the keyframes.
    """
    chord = _norms(keys[1:] + keys[:-1])
    bad = chord <= DEGENERATE_TOLERANCE
    if bad.any():
        i = int(np.argmax(bad))
        middle = times[i] + (times[i + 1] - times[i]) / 2
        raise InterpolationError(
            f"Expected {expected}, got {got.format(i=i, j=i + 1)}: the lerp passes through zero at "
            f"t = {_number(middle)}",
            field="keyframes", index=i + 1,
        )


def _normalise_lerp(rows: np.ndarray, t: np.ndarray, expected: str, got: str) -> np.ndarray:
    """Normalise lerped rows, refusing any of length at most DEGENERATE_TOLERANCE, naming its sample time."""
    n = _norms(rows)
    bad = n <= DEGENERATE_TOLERANCE
    if bad.any():
        i = int(np.argmax(bad))
        raise InterpolationError(
            f"Expected {expected}, got {got} of length {n[i]:.3g} at t = {_number(t[i])} (index {i})",
            field="times", index=i,
        )
    return rows / n[:, None]


# ---------------------------------------------------------------------------
# Interpolators
# ---------------------------------------------------------------------------

class Interpolator:
    """Validates keyframes and precomputes when built; samples rotations when called.

    Parameters
    ----------
    times : array-like, shape (K,)
        Keyframe times, finite and strictly increasing, K >= 2.
    keys : array-like, shape (K, 4) or (K, 2)
        Unit hub rotations: quaternions ``(w, x, y, z)`` in 3D, complex
        numbers ``(cos theta, sin theta)`` in 2D.
    dimension : {2, 3}
    path : {'shortest', 'direct'}
        See the module docstring.
    """

    method = ""

    def __init__(self, times, keys, *, dimension: int, path: str = "shortest"):
        if dimension not in (2, 3):
            raise InterpolationError(f"Expected `dimension` to be 2 or 3, got {dimension!r}", field="dimension")
        self.dimension = dimension
        self.path = _check_path(path)
        self.times = _check_keyframe_times(times)
        width = 4 if dimension == 3 else 2
        what = "quaternion keys (w, x, y, z)" if dimension == 3 else "complex keys (cos, sin)"
        keys = _check_values(keys, (width,), self.times.shape[0], what)
        if dimension == 3 and path == "shortest":
            keys = keys * _shortest_signs(keys)[:, None]
        self.keys = keys
        self._prepare()

    def _prepare(self) -> None:
        raise NotImplementedError

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def __call__(self, t) -> np.ndarray:
        """Unit hub rotations, shape (M, 4) or (M, 2), at the sample times ``t`` (M,)."""
        t = _check_sample_times(t, self.times[0], self.times[-1])
        if t.shape[0] <= _CHUNK:
            return self._evaluate(t) if t.size else np.empty((0, self.keys.shape[1]))
        out = np.empty((t.shape[0], self.keys.shape[1]))
        for begin in range(0, t.shape[0], _CHUNK):  # blocks of samples: temporaries stay in cache, memory bounded
            out[begin:begin + _CHUNK] = self._evaluate(t[begin:begin + _CHUNK])
        return out

    def __repr__(self) -> str:
        return (f"Interpolator(method={self.method!r}, dimension={self.dimension}, "
                f"keyframes={self.times.shape[0]}, times=[{_number(self.times[0])}, {_number(self.times[-1])}], "
                f"path={self.path!r})")

    def _refuse_opposite_direct(self) -> None:
        """3D with path='direct': consecutive q, -q would be a full turn about an undefined axis."""
        if self.dimension == 3 and self.path == "direct":
            chord = _norms(self.keys[1:] + self.keys[:-1])
            bad = chord <= DEGENERATE_TOLERANCE
            if bad.any():
                i = int(np.argmax(bad))
                raise InterpolationError(
                    f"Expected consecutive keyframes whose quaternions are not opposite with path='direct', "
                    f"got q and -q at keyframes {i} and {i + 1} (a full turn about an undefined axis)",
                    field="keyframes", index=i + 1,
                )

    def _plane(self):
        """Per segment: start key, unit direction ``u`` and angle, so that the slerp is ``_arc``."""
        if self.dimension == 2:
            start = self.keys[:-1]
            return start, _perpendicular(start), _wrapped_steps(self.keys)
        self._refuse_opposite_direct()
        u, angle = _orthogonal_direction(self.keys[:-1], self.keys[1:])
        return self.keys[:-1], u, angle


class _Slerp(Interpolator):
    method = "slerp"

    def _prepare(self) -> None:
        self._start, self._direction, self._angle = self._plane()

    def _evaluate(self, t):
        index, fraction = _locate(self.times, t)
        return _arc(_take(self._start, index), _take(self._direction, index), _take(self._angle, index), fraction)


class _Nlerp(Interpolator):
    method = "nlerp"

    def _prepare(self) -> None:
        if self.dimension == 2:
            _refuse_opposite(self.keys, self.times, "consecutive keyframes less than 180 degrees apart for nlerp in 2D",
                             "keyframes {i} and {j} 180 degrees apart")
        elif self.path == "direct":
            _refuse_opposite(self.keys, self.times, "consecutive keyframes whose quaternions are not opposite for "
                             "nlerp with path='direct'", "q and -q at keyframes {i} and {j}")
        step = self.keys[1:] - self.keys[:-1]
        total = self.keys[1:] + self.keys[:-1]
        # 1 - cos(alpha) and 2 (1 + cos(alpha)) from the chords: exact at tiny and at near-opposite angles
        self._one_minus_cos = 0.5 * np.einsum("ij,ij->i", step, step)
        self._chord_sum = np.einsum("ij,ij->i", total, total)

    def _fraction(self, index, fraction):
        return fraction

    def _evaluate(self, t):
        index, fraction = _locate(self.times, t)
        f = self._fraction(index, fraction)
        # |(1 - f) p + f q|^2 = (1 - 2 f)^2 + f (1 - f) |p + q|^2 for unit p, q: a sum of two
        # non-negative terms (no cancellation), a few scalar operations per sample; f = 0 and
        # f = 1 give the keys exactly.
        g = 1 - f
        inverse_norm = 1 / np.sqrt((g - f) ** 2 + (f * g) * _take(self._chord_sum, index))
        out = (g * inverse_norm)[:, None] * _take(self.keys[:-1], index)
        out += (f * inverse_norm)[:, None] * _take(self.keys[1:], index)
        return out


class _NlerpBlow(_Nlerp):
    method = "nlerp_blow"

    def _prepare(self) -> None:
        super()._prepare()
        self._k = blow_coefficient(self._one_minus_cos)

    def _fraction(self, index, fraction):
        k = _take(self._k, index)
        return fraction + k * fraction * (fraction - 1) * (2 * fraction - 1)


def blow_coefficient(one_minus_cos: np.ndarray) -> np.ndarray:
    """Our coefficient ``k`` of Blow's cubic ``s' = s + k s (s - 1)(2 s - 1)``, from ``u = 1 - cos(alpha)``.

    ``k = u (1/3 + B1 u + B2 u^2)``: vanishes as alpha goes to 0 like the
    error of nlerp does (the 1/3 is the exact small-angle optimum). For unit
    vectors ``u = |q1 - q0|^2 / 2``, exact even at tiny angles.
    """
    u = one_minus_cos
    return u * (1 / 3 + u * (BLOW_B1 + u * BLOW_B2))


class _Squad(Interpolator):
    method = "squad"

    def _prepare(self) -> None:
        h = np.diff(self.times)
        if self.dimension == 2:
            steps = _wrapped_steps(self.keys)
            self._steps = steps
            self._tangents = self._inner_tangents(steps, h)
            return
        self._refuse_opposite_direct()
        q = self.keys
        logs = quaternion_log(quaternion_multiply(quaternion_conjugate(q[:-1]), q[1:]))
        tangents = self._inner_tangents(logs, h)
        controls = quaternion_multiply(q, quaternion_exp(tangents))
        self._start, self._direction, self._angle = q[:-1], *_orthogonal_direction(q[:-1], q[1:])
        self._control, self._control_direction, self._control_angle = (
            controls[:-1], *_orthogonal_direction(controls[:-1], controls[1:]))

    @staticmethod
    def _inner_tangents(logs: np.ndarray, h: np.ndarray) -> np.ndarray:
        """``T_i`` for every key (zero at both ends): C1 in time across key i."""
        shape = (logs.shape[0] + 1, *logs.shape[1:])
        tangents = np.zeros(shape)
        if logs.shape[0] >= 2:
            before, after = h[:-1], h[1:]
            if logs.ndim == 2:
                before, after = before[:, None], after[:, None]
            tangents[1:-1] = -(before * logs[1:] - after * logs[:-1]) / (2 * (before + after))
        return tangents

    def _evaluate(self, t):
        index, fraction = _locate(self.times, t)
        blend = 2 * fraction * (1 - fraction)
        if self.dimension == 2:
            i = 0 if index is None else index
            offset = fraction * self._steps[i] + blend * (
                self._tangents[i] * (1 - fraction) + self._tangents[i + 1] * fraction)
            start = _take(self.keys[:-1], index)
            return _arc(start, _perpendicular(start), offset, np.ones_like(offset))
        a = _arc(_take(self._start, index), _take(self._direction, index), _take(self._angle, index), fraction)
        b = _arc(_take(self._control, index), _take(self._control_direction, index),
                 _take(self._control_angle, index), fraction)
        return slerp_rows(a, b, blend)


class _Spline(Interpolator):
    method = "spline"

    def _prepare(self) -> None:
        h = np.diff(self.times)
        if self.dimension == 2:
            steps = _wrapped_steps(self.keys)[:, None]  # (K - 1, 1): scalar rotation "vectors"
            rates, ends = self._rates(steps, h, None)
        else:
            self._refuse_opposite_direct()
            q = self.keys
            steps = 2 * quaternion_log(quaternion_multiply(quaternion_conjugate(q[:-1]), q[1:]))
            rates, ends = self._rates(steps, h, _rate_to_rotvec_dot(steps))
        hh = h[:, None]
        self._cubic = (-2 * steps + hh * rates + hh * ends) / hh ** 3
        self._quadratic = (3 * steps - 2 * hh * rates - hh * ends) / hh ** 2
        self._linear = rates

    def _rates(self, steps: np.ndarray, h: np.ndarray, to_dot):
        """Angular rates at the start of each segment, and rotation-vector derivatives at its end.

        ``steps`` (K - 1, m) are the rotation vectors of the segments; ``to_dot``
        (K - 1, 3, 3) maps the rate at a segment's end to the derivative of its
        rotation vector (None in 2D, where it is 1 and the spline is linear).
        The end rates are ``steps / h`` of the end segments. Continuity of the
        angular acceleration at the inner keys gives, for key j + 1,

            2/h_j R_j w_j + 4 (1/h_j + 1/h_j+1) w_j+1 + 2/h_j+1 A_j+1 w_j+2
                = 6 (r_j / h_j^2 + r_j+1 / h_j+1^2) - N(r_j, A_j w_j+1)

        with ``A = to_dot``, ``R = A^-1``, ``N`` the non-linear term; solved
        by fixed-point iteration on ``N`` as scipy does.
        """
        count, m = steps.shape
        rates = np.empty((count + 1, m))  # the rate at every key
        rates[0] = steps[0] / h[0]
        rates[-1] = steps[-1] / h[-1]
        if count == 1:
            return rates[:-1], steps / h[:, None]
        planar = to_dot is None
        if planar:  # angles: every map is 1, there is no non-linear term, one solve is exact
            to_dot = from_dot = np.ones((count, 1, 1))
        else:
            from_dot = _rotvec_dot_to_rate(steps)
        diagonal = (4 * (1 / h[:-1] + 1 / h[1:]))[:, None, None] * np.eye(m)
        lower = (2 / h[:-1])[:, None, None] * from_dot[:-1]
        upper = (2 / h[1:])[:, None, None] * to_dot[1:]
        system = _BlockTridiagonal(lower, diagonal, upper)
        rhs = 6 * (steps[:-1] / h[:-1, None] ** 2 + steps[1:] / h[1:, None] ** 2)
        rhs[0] -= 2 / h[0] * (from_dot[0] @ rates[0])
        rhs[-1] -= 2 / h[-1] * (to_dot[-1] @ rates[-1])
        rates[1:-1] = steps[:-1] / h[:-1, None]  # scipy's first guess: each segment's mean rate
        if planar:
            rates[1:-1] = system.solve(rhs)
        else:
            for _ in range(_SPLINE_MAX_ITERATIONS):  # fixed-point iteration, at most 10 steps
                dots = np.einsum("nij,nj->ni", to_dot[:-1], rates[1:-1])
                new = system.solve(rhs - _acceleration_nonlinear_term(steps[:-1], dots))
                converged = np.all(np.abs(new - rates[1:-1]) < _SPLINE_TOLERANCE * (1 + np.abs(new)))
                rates[1:-1] = new
                if converged:
                    break
        ends = np.einsum("nij,nj->ni", to_dot, rates[1:])
        return rates[:-1], ends

    def _evaluate(self, t):
        index, _ = _locate(self.times, t)
        start_time = self.times[0] if index is None else self.times[index]
        s = (t - start_time)[:, None]
        vector = ((_take(self._cubic, index) * s + _take(self._quadratic, index)) * s + _take(self._linear, index)) * s
        if self.dimension == 2:
            start = _take(self.keys[:-1], index)
            angle = vector[:, 0]
            return _arc(start, _perpendicular(start), angle, np.ones_like(angle))
        return _hamilton(_take(self.keys[:-1], index), quaternion_exp(0.5 * vector))


class _Bezier(Interpolator):
    method = "bezier"

    _CHUNK_ROWS = 1 << 18  # De Casteljau rows per pass (8 MiB per level of quaternions)

    def _prepare(self) -> None:
        count = self.times.shape[0]
        if count > BEZIER_MAX_KEYFRAMES:
            raise InterpolationError(
                f"Expected at most {BEZIER_MAX_KEYFRAMES} keyframes for bezier (each sample costs K (K - 1) / 2 "
                f"slerps), got {count}",
                field="keyframes",
            )
        if self.dimension == 2:
            self._angles = np.concatenate([[0.0], np.cumsum(_wrapped_steps(self.keys))])
            return
        self._refuse_opposite_direct()
        self._start, self._direction, self._angle = (
            self.keys[:-1], *_orthogonal_direction(self.keys[:-1], self.keys[1:]))

    def _evaluate(self, t):
        fraction = (t - self.times[0]) / (self.times[-1] - self.times[0])
        out = np.empty((t.shape[0], self.keys.shape[1]))
        chunk = max(1, self._CHUNK_ROWS // self.times.shape[0])
        for begin in range(0, t.shape[0], chunk):  # blocks of samples, to bound the De Casteljau triangle's memory
            f = fraction[begin:begin + chunk]
            out[begin:begin + f.shape[0]] = self._de_casteljau(f)
        return out

    def _de_casteljau(self, f: np.ndarray) -> np.ndarray:
        count, m = self.times.shape[0], f.shape[0]
        if self.dimension == 2:
            # on the circle slerp is linear in the unwrapped angle: De Casteljau on the angles
            points = np.broadcast_to(self._angles[:, None], (count, m))
            for _ in range(count - 1):  # a loop over the control points
                points = points[:-1] + f * (points[1:] - points[:-1])
            start = self.keys[:1]
            return _arc(start, _perpendicular(start), points[0], np.ones(m))
        # the first level from the precomputed arcs between control points, then slerps between rows
        level = _arc(np.repeat(self._start, m, axis=0), np.repeat(self._direction, m, axis=0),
                     np.repeat(self._angle, m), np.tile(f, count - 1))
        for depth in range(count - 2, 0, -1):  # a loop over the control points
            rows = level.reshape(depth + 1, m, 4)
            level = slerp_rows(rows[:-1].reshape(-1, 4), rows[1:].reshape(-1, 4), np.tile(f, depth))
        return level


_CLASSES = {cls.method: cls for cls in (_Slerp, _Nlerp, _NlerpBlow, _Squad, _Spline, _Bezier)}


def make_interpolator(method: str, times, keys, *, dimension: int, path: str = "shortest") -> Interpolator:
    """Build the interpolator of ``method`` through hub ``keys`` at keyframe ``times``.

    Parameters
    ----------
    method : str
        One of :data:`HUB_METHODS` (``lerp`` needs the keyframes' own format:
        use :func:`lerp_values`).
    times : array-like, shape (K,)
        Keyframe times, finite and strictly increasing, K >= 2.
    keys : array-like, shape (K, 4) or (K, 2)
        Unit quaternions ``(w, x, y, z)`` (dimension 3) or unit complex
        numbers ``(cos theta, sin theta)`` (dimension 2).
    dimension : {2, 3}
    path : {'shortest', 'direct'}
        Quaternion sign handling; see the module docstring.

    Returns
    -------
    Interpolator
        Call it with sample times (M,) in ``[times[0], times[-1]]`` to get
        unit hub rows (M, 4) or (M, 2), not canonicalised.

    Raises
    ------
    InterpolationError
        Unknown method or path, bad times or keys, or keys for which the
        method is undefined (``nlerp`` through zero, opposite quaternions with
        ``path='direct'``, too many ``bezier`` control points).
    """
    cls = _CLASSES.get(method)
    if cls is None:
        if method == "lerp":
            raise InterpolationError(
                "Expected a method that works on hub rotations, got 'lerp', which needs the keyframes' own format "
                "(use lerp_values)", field="method")
        raise InterpolationError(f"Expected `method` to be one of {', '.join(map(repr, METHODS))}, got {method!r}",
                                 field="method")
    return cls(times, keys, dimension=dimension, path=path)


# ---------------------------------------------------------------------------
# lerp in the keyframes' own format
# ---------------------------------------------------------------------------

# Columns that are angles, lerped by their wrapped difference.
_ANGLE_COLUMNS = {"angle_2d": slice(None), "euler": slice(None), "axis_angle": slice(3, 4)}


def lerp_values(format_name: str, values, times, t, *, path: str = "shortest") -> np.ndarray:
    """Lerp raw keyframe values component-wise in their own format, then project back to a rotation.

    Parameters
    ----------
    format_name : str
        One of :data:`LERP_FORMATS`.
    values : array-like, shape (K, ...)
        One raw value per keyframe, angles in radians, matrices for column
        vectors (``v' = M v``): ``angle_2d`` (K,); ``complex_2d``,
        ``spinor_2d`` (K, 2); ``matrix_2d`` (K, 2, 2); ``quaternion`` (K, 4)
        in any component order; ``matrix`` (K, 3, 3); ``euler`` (K, 3), in the
        keyframes' sequence; ``axis_angle`` (K, 4) as ``(x, y, z, angle)``;
        ``rotation_vector`` and ``mrp`` (K, 3).
    times : array-like, shape (K,)
        Keyframe times, finite and strictly increasing.
    t : array-like, shape (M,)
        Sample times within ``[times[0], times[-1]]``.
    path : {'shortest', 'direct'}
        For the double covers (``quaternion``, ``spinor_2d``): ``shortest``
        flips each value into the hemisphere of the one before it.

    Returns
    -------
    ndarray, shape (M, ...)
        Sampled raw values of the same format, each a valid rotation, for the
        caller to decode:

        * every angle (``angle_2d``, the three ``euler`` angles, the angle of
          ``axis_angle``) moves by its wrapped difference in (-pi, pi], so
          30 -> 390 degrees does not spin; angles are not wrapped afterwards;
        * ``rotation_vector`` and ``mrp`` are lerped component-wise as given;
        * ``axis_angle``'s axis, ``spinor_2d`` and ``quaternion`` are lerped
          and normalised; ``quaternion`` and ``complex_2d`` are exactly
          ``nlerp``;
        * ``matrix`` and ``matrix_2d`` are lerped element-wise and
          orthonormalised by Gram-Schmidt on the columns (the last column
          completed with the positive orientation).

    Raises
    ------
    InterpolationError
        A lerp that passes within DEGENERATE_TOLERANCE of zero where it must
        be normalised: a matrix lerp at a sample time (naming it), or opposite
        keys for nlerp (naming the midpoint time). A lerp that overflows
        (keys near the float limit), naming the first keyframe of its segment.
    """
    if format_name not in LERP_SHAPES:
        raise InterpolationError(
            f"Expected a format to lerp, one of {', '.join(map(repr, LERP_FORMATS))}, got {format_name!r}",
            field="format")
    _check_path(path)
    key_times = _check_keyframe_times(times)
    trailing = LERP_SHAPES[format_name]
    v = _check_values(values, trailing, key_times.shape[0], f"{format_name} values")
    if format_name in ("quaternion", "complex_2d"):
        return make_interpolator("nlerp", key_times, v, dimension=3 if format_name == "quaternion" else 2,
                                 path=path)(t)
    samples = _check_sample_times(t, key_times[0], key_times[-1])
    flat = v.reshape(key_times.shape[0], -1)
    if format_name == "spinor_2d":
        if path == "shortest":
            flat = flat * _shortest_signs(flat)[:, None]
        else:
            _refuse_opposite(flat, key_times, "consecutive spinors that are not opposite with path='direct'",
                             "s and -s at keyframes {i} and {j}")
    index, fraction = _locate(key_times, samples)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below, naming its keyframes
        steps = flat[1:] - flat[:-1]
        angles = _ANGLE_COLUMNS.get(format_name)
        if angles is not None:
            steps[:, angles] = wrap_angle(steps[:, angles])
        rows = fraction[:, None] * _take(steps, index)
        rows += _take(flat[:-1], index)
    overflow = ~np.isfinite(rows).all(axis=1)
    if overflow.any():
        i = int(np.argmax(overflow))
        k = 0 if index is None else int(index[i])
        raise InterpolationError(
            f"Expected keyframe values whose lerp fits a 64-bit float, got an overflow between keyframes {k} and "
            f"{k + 1} at t = {_number(samples[i])}", field="keyframes", index=k)
    if format_name == "spinor_2d":
        rows = rows / _norms(rows)[:, None]  # never near zero: opposite spinors were flipped or refused
    elif format_name == "axis_angle":
        rows[:, :3] = _normalise_lerp(rows[:, :3], samples, "a lerped axis that can be normalised", "an axis")
    elif format_name in ("matrix", "matrix_2d"):
        rows = _gram_schmidt(rows.reshape(-1, *trailing), samples)
    return rows.reshape(samples.shape[0], *trailing)


def _gram_schmidt(m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Orthonormalise the columns of lerped matrices (M, d, d) into rotations, refusing (near-)singular ones."""
    expected = "a lerped matrix that Gram-Schmidt can orthonormalise"
    first = _normalise_lerp(m[:, :, 0], t, expected, "a first column")
    if m.shape[1] == 2:
        return np.stack([first, _perpendicular(first)], axis=2)
    second = m[:, :, 1] - np.einsum("ij,ij->i", first, m[:, :, 1])[:, None] * first
    second = _normalise_lerp(second, t, expected, "a second column residual")
    return np.stack([first, second, np.cross(first, second)], axis=2)


__all__ = [
    "BEZIER_MAX_KEYFRAMES", "BLOW_B1", "BLOW_B2", "BLOW_PUBLISHED", "DEGENERATE_TOLERANCE", "HUB_METHODS",
    "Interpolator", "LERP_FORMATS", "LERP_SHAPES", "METHODS", "PATHS", "blow_coefficient", "lerp_values",
    "make_interpolator", "quaternion_exp", "quaternion_log", "slerp_rows",
]
