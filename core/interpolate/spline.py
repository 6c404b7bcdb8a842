"""spline: the C2 cubic rotation spline of scipy's ``RotationSpline``.

On each segment the rotation vector of ``q_i* q(t)`` is a cubic in time; the
angular rates at the inner keys make the angular acceleration continuous and
solve a block tridiagonal system (by cyclic reduction, see
:mod:`._spline_solver`) inside a fixed-point iteration for its non-linear
term; the end rates are those of the end segments. In 2D this is a cubic
spline in the unwrapped angle with the same end condition (the end slopes
are those of the end segments), so a 2D spline equals the 3D spline of the
same rotations about z.
"""

from __future__ import annotations

import numpy as np

from .._errors import InterpolationError
from .._quaternion import quaternion_conjugate, quaternion_multiply
from ._base import Interpolator, _locate, _number, _take
from ._spline_solver import _acceleration_nonlinear_term, _BlockTridiagonal, _rate_to_rotvec_dot, _rotvec_dot_to_rate
from .geodesic import _arc, _quarter_turn, _wrapped_steps, quaternion_exp, quaternion_log

#: The keyframe time steps a spline takes: its coefficients divide by h^3, which leaves the float range beyond them.
SPLINE_MIN_STEP = 1e-100
SPLINE_MAX_STEP = 1e100

# scipy's RotationSpline stopping rule for the fixed-point iteration of the
# angular rates, kept so that both stop after the same iterations.
_SPLINE_MAX_ITERATIONS = 10
_SPLINE_TOLERANCE = 1e-9


class _Spline(Interpolator):
    method = "spline"

    def _prepare(self) -> None:
        h = np.diff(self.times)
        # Its cubic terms divide by h^3: beyond these steps that underflows or overflows, and the curve was NaN,
        # or missed the keyframes by a radian, without a word.
        outside = (h < SPLINE_MIN_STEP) | (h > SPLINE_MAX_STEP)
        if outside.any():
            i = int(np.argmax(outside))
            raise InterpolationError(
                f"Expected keyframe time steps between {SPLINE_MIN_STEP:g} and {SPLINE_MAX_STEP:g} for spline, got "
                f"{_number(h[i])} from keyframe {i} to {i + 1}: scale the times",
                field="keyframes",
                index=i + 1,
            )
        if self.dimension == 2:
            steps = _wrapped_steps(self.keys)[:, None]  # (K - 1, 1): scalar rotation "vectors"
            rates, ends = self._rates(steps, h, None)
        else:
            self._refuse_opposite_direct()
            q = self.keys
            steps = 2 * quaternion_log(quaternion_multiply(quaternion_conjugate(q[:-1]), q[1:]))
            rates, ends = self._rates(steps, h, _rate_to_rotvec_dot(steps))
        hh = h[:, None]
        self._cubic = (-2 * steps + hh * rates + hh * ends) / hh**3
        self._quadratic = (3 * steps - 2 * hh * rates - hh * ends) / hh**2
        self._linear = rates

    def _rates(self, steps: np.ndarray, h: np.ndarray, to_dot: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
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
        if to_dot is None:  # angles: every map is 1, there is no non-linear term, one solve is exact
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

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        index, _ = _locate(self.times, t)
        start_time = self.times[0] if index is None else self.times[index]
        s = (t - start_time)[:, None]
        vector = ((_take(self._cubic, index) * s + _take(self._quadratic, index)) * s + _take(self._linear, index)) * s
        if self.dimension == 2:
            start = _take(self.keys[:-1], index)
            angle = vector[:, 0]
            return _arc(start, _quarter_turn(start), angle, np.ones_like(angle))
        return quaternion_multiply(_take(self.keys[:-1], index), quaternion_exp(0.5 * vector))
