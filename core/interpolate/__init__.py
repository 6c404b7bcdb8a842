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
Each family's module docstring defines it in full.

``slerp`` (:mod:`.geodesic`)
    Piecewise geodesic, constant angular speed within each segment.
``nlerp``, ``nlerp_blow`` (:mod:`.nlerp`)
    Normalised linear interpolation, piecewise; ``nlerp_blow`` at Blow's
    corrected parameter, much closer to slerp.
``lerp`` (:mod:`.own_format`)
    Component-wise in the keyframes' own format, by each format's ``LerpRule``: see
    ``core.lerp_keyframes`` and :mod:`core.interpolate.own_format`.
    It cannot work on hub rotations, so :func:`make_interpolator` refuses it.
``squad`` (:mod:`.squad`)
    Shoemake's spherical quadrangle, C1 in time for uneven times.
``spline`` (:mod:`.spline`)
    The C2 cubic rotation spline of scipy's ``RotationSpline``.
``bezier`` (:mod:`.bezier`)
    De Casteljau's construction with slerp, the keys being the control
    points; at most :data:`BEZIER_MAX_KEYFRAMES` of them.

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
import numpy.typing as npt

from .._errors import InterpolationError
from .._planar import complex_from_spinor
from ._base import DEGENERATE_TOLERANCE, PATHS, Interpolator
from .bezier import BEZIER_MAX_KEYFRAMES, _Bezier
from .geodesic import _Slerp, quaternion_exp, quaternion_log, slerp_rows
from .nlerp import BLOW_B1, BLOW_B2, BLOW_PUBLISHED, _Nlerp, _NlerpBlow, blow_coefficient
from .own_format import lerp_rows
from .spline import _Spline
from .squad import _Squad

#: Interpolation methods, in the order the catalogue lists them.
METHODS = ("slerp", "nlerp", "nlerp_blow", "lerp", "squad", "spline", "bezier")

#: The methods :func:`make_interpolator` builds (every method but ``lerp``).
HUB_METHODS = tuple(m for m in METHODS if m != "lerp")

_CLASSES = {cls.method: cls for cls in (_Slerp, _Nlerp, _NlerpBlow, _Squad, _Spline, _Bezier)}


def make_interpolator(
    method: str, times: npt.ArrayLike, keys: npt.ArrayLike, *, dimension: int, path: str = "shortest"
) -> Interpolator:
    """Build the interpolator of ``method`` through hub ``keys`` at keyframe ``times``.

    Parameters
    ----------
    method : str
        One of :data:`HUB_METHODS` (``lerp`` needs the keyframes' own format:
        use ``core.lerp_keyframes``).
    times : array-like, shape (K,)
        Keyframe times, finite and strictly increasing, K >= 2.
    keys : array-like, shape (K, 4) or (K, 2)
        Unit quaternions ``(w, x, y, z)`` (dimension 3) or unit complex
        numbers ``(cos theta, sin theta)`` (dimension 2).
    dimension : {2, 3}
    path : {'shortest', 'direct'}
        Quaternion sign handling; see the package docstring.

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
                "(use lerp_keyframes)",
                field="method",
            )
        raise InterpolationError(
            f"Expected `method` to be one of {', '.join(map(repr, METHODS))}, got {method!r}", field="method"
        )
    return cls(times, keys, dimension=dimension, path=path)


def interpolate_spinors(method: str, times: npt.ArrayLike, spinors: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """2D ``method`` with ``path='direct'`` on unit spinors (K, 2), their signs kept: unit complex numbers (M, 2)
    at ``samples``. A unit complex number (the 2D hub) has no double cover, so ``make_interpolator`` has one path in
    2D; a spinor (re, im) is the quaternion about z (re, 0, 0, im), so this is the 3D method on those (2D nlerp is
    then the spinors' nlerp). Consecutive opposite spinors, a full turn either way, are refused."""
    opposite = np.flatnonzero(np.hypot(*(spinors[1:] + spinors[:-1]).T) <= DEGENERATE_TOLERANCE)
    if opposite.size:
        i = int(opposite[0])
        raise InterpolationError(
            f"Expected consecutive spinor keyframes that are not opposite with path='direct', got s and -s at "
            f"keyframes {i} and {i + 1} (a full turn, which could go either way)",
            field="spinors",
            index=i + 1,
        )
    about_z = np.zeros((spinors.shape[0], 4))
    about_z[:, 0], about_z[:, 3] = spinors[:, 0], spinors[:, 1]
    turned = make_interpolator(method, times, about_z, dimension=3, path="direct")(samples)
    return complex_from_spinor(np.ascontiguousarray(turned[:, [0, 3]]))


__all__ = [
    "BEZIER_MAX_KEYFRAMES",
    "BLOW_B1",
    "BLOW_B2",
    "BLOW_PUBLISHED",
    "DEGENERATE_TOLERANCE",
    "HUB_METHODS",
    "Interpolator",
    "METHODS",
    "PATHS",
    "blow_coefficient",
    "interpolate_spinors",
    "lerp_rows",
    "make_interpolator",
    "quaternion_exp",
    "quaternion_log",
    "slerp_rows",
]
