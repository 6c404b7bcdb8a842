"""The C2 rotation spline's linear algebra: the rate/rotation-vector maps and a block tridiagonal solver.

On a segment the rotation is ``q_i exp(r(t) / 2)`` with ``r`` the rotation
vector. The spline needs the maps between the body angular rate and ``dr/dt``
(:func:`_rate_to_rotvec_dot`, :func:`_rotvec_dot_to_rate`), the part of the
angular acceleration quadratic in ``dr/dt``
(:func:`_acceleration_nonlinear_term`), and a solver for the block
tridiagonal system of the inner rates (:class:`_BlockTridiagonal`). The
coefficient functions of the rotation angle switch to their Taylor series at
small angles, where the closed forms cancel.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._arrays import row_norms

# Below this angle (rad) the spline's coefficient functions use their Taylor
# series (seven terms: truncation below 1e-16 relative); above it, the closed
# forms lose at most ~1e-12 to cancellation (scipy switches at 1e-4, where
# the closed forms have lost most of their digits).
_SERIES_BELOW = 0.3


def _horner(coefficients: tuple[float, ...], x: np.ndarray) -> np.ndarray:
    out = np.full_like(x, coefficients[-1])
    for c in coefficients[-2::-1]:  # a loop over the few series terms
        out = out * x + c
    return out


def _series_or_closed(
    n: np.ndarray, series: tuple[float, ...], closed: Callable[[np.ndarray], np.ndarray]
) -> np.ndarray:
    """``closed(n)`` where ``n >= _SERIES_BELOW``, else the series in ``n^2``."""
    small = n < _SERIES_BELOW
    out = _horner(series, n * n)
    if not small.all():
        big = n[~small]
        out[~small] = closed(big)
    return out


# Taylor coefficients (in n^2) of the spline's coefficient functions of the
# rotation angle n, seven terms each (exact fractions from a series expansion).
_K_RATE_TO_DOT = (
    1 / 12,
    1 / 720,
    1 / 30240,
    1 / 1209600,
    1 / 47900160,
    691 / 1307674368000,
    1 / 74724249600,
)  # (1 - (n/2) cot(n/2)) / n^2
_K1_DOT_TO_RATE = (
    1 / 2,
    -1 / 24,
    1 / 720,
    -1 / 40320,
    1 / 3628800,
    -1 / 479001600,
    1 / 87178291200,
)  # (1 - cos n) / n^2
_K2_DOT_TO_RATE = (
    1 / 6,
    -1 / 120,
    1 / 5040,
    -1 / 362880,
    1 / 39916800,
    -1 / 6227020800,
    1 / 1307674368000,
)  # (n - sin n) / n^3
_K1_ACCELERATION = (
    1 / 12,
    -1 / 180,
    1 / 6720,
    -1 / 453600,
    1 / 47900160,
    -1 / 7264857600,
    1 / 1494484992000,
)  # (2 (1 - cos n) - n sin n) / n^4
_K2_ACCELERATION = (
    -1 / 60,
    1 / 1260,
    -1 / 60480,
    1 / 4989600,
    -1 / 622702080,
    1 / 108972864000,
    -1 / 25406244864000,
)  # (3 sin n - n cos n - 2 n) / n^5


def _one_minus_cos(n: np.ndarray) -> np.ndarray:
    value: np.ndarray = 2 * np.sin(n / 2) ** 2
    return value


def _skew(r: np.ndarray) -> np.ndarray:
    s = np.zeros((r.shape[0], 3, 3))
    s[:, 0, 1], s[:, 0, 2], s[:, 1, 2] = -r[:, 2], r[:, 1], -r[:, 0]
    s[:, 1, 0], s[:, 2, 0], s[:, 2, 1] = r[:, 2], -r[:, 1], r[:, 0]
    return s


def _rate_to_rotvec_dot(r: np.ndarray) -> np.ndarray:
    """Matrices (N, 3, 3) mapping the body angular rate at ``exp(r)`` to the derivative of the rotation vector ``r``."""
    n = row_norms(r)
    k = _series_or_closed(n, _K_RATE_TO_DOT, lambda m: (1 - 0.5 * m / np.tan(0.5 * m)) / m**2)
    s = _skew(r)
    maps: np.ndarray = np.eye(3) + 0.5 * s + k[:, None, None] * (s @ s)
    return maps


def _rotvec_dot_to_rate(r: np.ndarray) -> np.ndarray:
    """The inverses of :func:`_rate_to_rotvec_dot`: rotation vector derivative to body angular rate."""
    n = row_norms(r)
    k1 = _series_or_closed(n, _K1_DOT_TO_RATE, lambda m: _one_minus_cos(m) / m**2)
    k2 = _series_or_closed(n, _K2_DOT_TO_RATE, lambda m: (m - np.sin(m)) / m**3)
    s = _skew(r)
    maps: np.ndarray = np.eye(3) - k1[:, None, None] * s + k2[:, None, None] * (s @ s)
    return maps


def _acceleration_nonlinear_term(r: np.ndarray, r_dot: np.ndarray) -> np.ndarray:
    """The part of the angular acceleration quadratic in ``r_dot``: ``(d/dt of the rate matrix) r_dot``."""
    n = row_norms(r)
    k1 = _series_or_closed(n, _K1_ACCELERATION, lambda m: (2 * _one_minus_cos(m) - m * np.sin(m)) / m**4)
    k2 = _series_or_closed(n, _K2_ACCELERATION, lambda m: (3 * np.sin(m) - m * np.cos(m) - 2 * m) / m**5)
    k3 = _series_or_closed(n, _K2_DOT_TO_RATE, lambda m: (m - np.sin(m)) / m**3)
    dp = np.einsum("ij,ij->i", r, r_dot)[:, None]
    cp = np.cross(r, r_dot)
    term: np.ndarray = dp * (k1[:, None] * cp + k2[:, None] * np.cross(r, cp)) + k3[:, None] * np.cross(r_dot, cp)
    return term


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
        for _, alpha, gamma, has_left, has_right, _, _, _ in self.levels:
            reduced = rhs[0::2].copy()
            reduced[has_left] -= np.einsum("nij,nj->ni", alpha[has_left], rhs[1::2][: has_left.sum()])
            reduced[has_right] -= np.einsum("nij,nj->ni", gamma[has_right], rhs[1::2][: has_right.sum()])
            stack.append(rhs)
            rhs = reduced
        x: np.ndarray = np.einsum("nij,nj->ni", self.last_inverse, rhs)
        for (n, _, _, _, _, d_odd_inv, lower_odd, upper_odd), level_rhs in zip(
            self.levels[::-1], stack[::-1], strict=True
        ):
            full = np.empty((n, x.shape[1]))
            full[0::2] = x
            odd_rhs = level_rhs[1::2].copy()
            odd_rhs -= np.einsum("nij,nj->ni", lower_odd, x[: odd_rhs.shape[0]])
            right = x[1:]  # x_j+1 of each odd j, where it exists
            odd_rhs[: right.shape[0]] -= np.einsum("nij,nj->ni", upper_odd[: right.shape[0]], right)
            full[1::2] = np.einsum("nij,nj->ni", d_odd_inv, odd_rhs)
            x = full
        return x
