"""bezier: De Casteljau's construction with slerp, the keys being the control points.

The keys are taken after the ``path`` flips. The curve passes through the
first and the last key only; the sample times map ``times[0]`` to 0 and
``times[-1]`` to 1, the inner keyframe times only order the control points.
Each sample costs K (K - 1) / 2 slerps, so at most
:data:`BEZIER_MAX_KEYFRAMES` keys. In 2D it is the Bezier curve of the
unwrapped angles, which equals the 3D curve of the same rotations about z.
"""

from __future__ import annotations

import numpy as np

from .._errors import InterpolationError
from ._base import Interpolator
from .geodesic import _arc, _orthogonal_direction, _quarter_turn, _wrapped_steps, slerp_rows

#: Bezier control points at most (each sample costs K (K - 1) / 2 slerps).
BEZIER_MAX_KEYFRAMES = 64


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
            self.keys[:-1],
            *_orthogonal_direction(self.keys[:-1], self.keys[1:]),
        )

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        fraction = (t - self.times[0]) / (self.times[-1] - self.times[0])
        out = np.empty((t.shape[0], self.keys.shape[1]))
        chunk = max(1, self._CHUNK_ROWS // self.times.shape[0])
        for begin in range(0, t.shape[0], chunk):  # blocks of samples, to bound the De Casteljau triangle's memory
            f = fraction[begin : begin + chunk]
            out[begin : begin + f.shape[0]] = self._de_casteljau(f)
        return out

    def _de_casteljau(self, f: np.ndarray) -> np.ndarray:
        count, m = self.times.shape[0], f.shape[0]
        if self.dimension == 2:
            # on the circle slerp is linear in the unwrapped angle: De Casteljau on the angles
            points = np.broadcast_to(self._angles[:, None], (count, m))
            for _ in range(count - 1):  # a loop over the control points
                points = points[:-1] + f * (points[1:] - points[:-1])
            start = self.keys[:1]
            return _arc(start, _quarter_turn(start), points[0], np.ones(m))
        # the first level from the precomputed arcs between control points, then slerps between rows
        level = _arc(
            np.repeat(self._start, m, axis=0),
            np.repeat(self._direction, m, axis=0),
            np.repeat(self._angle, m),
            np.tile(f, count - 1),
        )
        for depth in range(count - 2, 0, -1):  # a loop over the control points
            rows = level.reshape(depth + 1, m, 4)
            level = slerp_rows(rows[:-1].reshape(-1, 4), rows[1:].reshape(-1, 4), np.tile(f, depth))
        return level
