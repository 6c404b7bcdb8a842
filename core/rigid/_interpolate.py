"""Sampled interpolation of rigid transforms between keyframes: screw motion (``sclerp``) or ``slerp`` + lerp.

Keyframes and samples follow ``core.interpolate``: times (K,) finite and strictly increasing, K >= 2; sample
times within ``[times[0], times[-1]]``; piecewise, segment by segment.

``sclerp``
    Screw linear interpolation: within segment i, ``T(s) = T_i exp(s log(T_i^-1 T_i+1))``, the constant-speed
    screw motion from one key to the next (a rotation about an axis in space and a slide along it), as
    pytransform3d's ``dual_quaternion_sclerp`` (its dual quaternion ``dq_i (dq_i* dq_i+1)^s``). With
    ``path='shortest'`` each key's quaternion is first flipped into the hemisphere of the one before, so each
    segment turns by at most 180 degrees; ``direct`` keeps the signs as given (pytransform3d's behaviour),
    and refuses consecutive keys whose quaternions are opposite.
``slerp``
    The rotation by slerp (``core.interpolate``, same ``path`` rule) and the translation by lerp, decoupled:
    the origin moves on a straight line while the body turns.

2D transforms interpolate as 3D ones in the xy plane, which stay in it; in 2D both paths are the same.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._errors import InterpolationError
from ..interpolate import make_interpolator, quaternion_exp, quaternion_log
from ..interpolate._base import (
    _check_keyframe_times,
    _check_path,
    _check_sample_times,
    _check_values,
    _locate,
    _refuse_opposite,
    _shortest_signs,
    _take,
)
from . import _se3

#: Interpolation methods of transforms.
TRANSFORM_METHODS = ("sclerp", "slerp")


class TransformInterpolator:
    """Validates keyframe times and hub keys (K, 7) or (K, 4) when built; samples hub transforms when called."""

    def __init__(
        self, method: str, times: npt.ArrayLike, keys: npt.ArrayLike, *, dimension: int, path: str = "shortest"
    ) -> None:
        if method not in TRANSFORM_METHODS:
            raise InterpolationError(
                f"Expected `method` to be one of {', '.join(map(repr, TRANSFORM_METHODS))}, got {method!r}",
                field="method",
            )
        self.method, self.dimension, self.path = method, dimension, _check_path(path)
        self.times = _check_keyframe_times(times)
        what = "transform keys (w, x, y, z, tx, ty, tz)" if dimension == 3 else "transform keys (cos, sin, tx, ty)"
        rows = _check_values(keys, (_se3.width(dimension),), self.times.shape[0], what)
        self._keys = rows
        if method == "sclerp":
            self._prepare_screws(rows if dimension == 3 else _se3.embed(rows))

    def _prepare_screws(self, hub: np.ndarray) -> None:
        """Per segment: the start key and the twist (omega, v) of ``T_i^-1 T_i+1``."""
        hub = hub.copy()
        q = hub[:, :4]
        if self.path == "shortest" or self.dimension == 2:
            q *= _shortest_signs(q)[:, None]
        else:
            _refuse_opposite(
                q,
                self.times,
                "consecutive keyframes whose quaternions are not opposite with path='direct'",
                "q and -q at keyframes {i} and {j} (a full turn about an undefined axis)",
            )
        start = hub[:-1]
        relative = _se3.compose_pair(hub[1:], _se3.inverse(start, 3), 3)
        omega = 2 * quaternion_log(relative[:, :4])
        self._start = start
        self._omega = omega
        self._twist = _se3.twist_from_translation(omega, relative[:, 4:])

    def __call__(self, t: npt.ArrayLike) -> np.ndarray:
        """Hub transforms (M, 7) or (M, 4) at sample times ``t`` (M,); rotations not canonicalised."""
        samples = _check_sample_times(t, self.times[0], self.times[-1])
        if self.method == "slerp":
            return self._slerp(samples)
        index, fraction = _locate(self.times, samples)
        f = fraction[:, None]
        omega = _take(self._omega, index) * f
        step = _se3.join(quaternion_exp(omega * 0.5), _se3.translation_from_twist(omega, _take(self._twist, index) * f))
        out = _se3.compose_pair(step, _take(self._start, index), 3)
        return out if self.dimension == 3 else _se3.project(out)

    def _slerp(self, samples: np.ndarray) -> np.ndarray:
        rotation, translation = _se3.split(self._keys, self.dimension)
        rotations = make_interpolator(
            "slerp", self.times, np.ascontiguousarray(rotation), dimension=self.dimension, path=self.path
        )(samples)
        index, fraction = _locate(self.times, samples)
        first = _take(translation[:-1], index)
        moved: np.ndarray = first + fraction[:, None] * (_take(translation[1:], index) - first)
        return _se3.join(rotations, moved)


__all__ = ["TRANSFORM_METHODS", "TransformInterpolator"]
