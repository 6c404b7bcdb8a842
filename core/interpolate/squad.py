"""squad: Shoemake's spherical quadrangle, C1 in time.

``slerp(slerp(q_i, q_i+1, s), slerp(a_i, a_i+1, s), 2 s (1 - s))``. The
inner control points are ``a_i = q_i exp(T_i)`` with ``T_i = -(h_i-1 L_i -
h_i L_i-1) / (2 (h_i-1 + h_i))``, ``L_i = log(q_i* q_i+1)``, ``h_i`` the
segment durations, which makes the angular velocity at key i from both sides
``(L_i-1 + L_i) / (h_i-1 + h_i)``: C1 in time for uneven times. With even
times it is Shoemake's ``-(L_i - L_i-1) / 4``. The end keys have ``a = q``,
so two keys give slerp.

In 2D the same construction runs on the wrapped angle steps, and equals the
3D squad of the same rotations about z.
"""

from __future__ import annotations

import numpy as np

from .._quaternion import quaternion_conjugate, quaternion_multiply
from ._base import Interpolator, _locate, _take
from .geodesic import (
    _arc,
    _orthogonal_direction,
    _quarter_turn,
    _wrapped_steps,
    quaternion_exp,
    quaternion_log,
    slerp_rows,
)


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
            controls[:-1],
            *_orthogonal_direction(controls[:-1], controls[1:]),
        )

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

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        index, fraction = _locate(self.times, t)
        blend = 2 * fraction * (1 - fraction)
        if self.dimension == 2:
            i = 0 if index is None else index
            offset = fraction * self._steps[i] + blend * (
                self._tangents[i] * (1 - fraction) + self._tangents[i + 1] * fraction
            )
            start = _take(self.keys[:-1], index)
            return _arc(start, _quarter_turn(start), offset, np.ones_like(offset))
        a = _arc(_take(self._start, index), _take(self._direction, index), _take(self._angle, index), fraction)
        b = _arc(
            _take(self._control, index),
            _take(self._control_direction, index),
            _take(self._control_angle, index),
            fraction,
        )
        return slerp_rows(a, b, blend)
