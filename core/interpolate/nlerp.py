"""nlerp and nlerp_blow: normalised linear interpolation, plain and corrected.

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
"""

from __future__ import annotations

import numpy as np

from .. import _native
from ._base import Interpolator, _locate, _refuse_opposite, _take

#: Blow's correction ``k = u (1/3 + B1 u + B2 u^2)``, ``u = 1 - cos(alpha)``;
#: fitted by benchmarks/fit_nlerp_blow.py (minimax of the error relative to the
#: best k for each angle, rotation angles in (0, 180] degrees).
BLOW_B1 = 0.09029078
BLOW_B2 = 0.04184894

#: Blow's published constants, ``k = 0.5855064 (1 - 0.8228677 cos(alpha))^2``
#: (kept for the comparison in the docs and tests).
BLOW_PUBLISHED = (0.8228677, 0.5855064)


def blow_coefficient(one_minus_cos: np.ndarray) -> np.ndarray:
    """Our coefficient ``k`` of Blow's cubic ``s' = s + k s (s - 1)(2 s - 1)``, from ``u = 1 - cos(alpha)``.

    ``k = u (1/3 + B1 u + B2 u^2)``: vanishes as alpha goes to 0 like the
    error of nlerp does (the 1/3 is the exact small-angle optimum). For unit
    vectors ``u = |q1 - q0|^2 / 2``, exact even at tiny angles.
    """
    u = one_minus_cos
    return u * (1 / 3 + u * (BLOW_B1 + u * BLOW_B2))


class _Nlerp(Interpolator):
    method = "nlerp"
    _one_pass = True  # with the C kernels: rs_nlerp, from the sample times to the rows
    #: Each segment's coefficient of Blow's corrected fraction, for the C kernel; None: the fraction as it is.
    _blow: np.ndarray | None = None

    def _prepare(self) -> None:
        if self.dimension == 2:
            _refuse_opposite(
                self.keys,
                self.times,
                "consecutive keyframes less than 180 degrees apart for nlerp in 2D",
                "keyframes {i} and {j} 180 degrees apart",
            )
        elif self.path == "direct":
            _refuse_opposite(
                self.keys,
                self.times,
                "consecutive keyframes whose quaternions are not opposite for nlerp with path='direct'",
                "q and -q at keyframes {i} and {j}",
            )
        step = self.keys[1:] - self.keys[:-1]
        total = self.keys[1:] + self.keys[:-1]
        # 1 - cos(alpha) and 2 (1 + cos(alpha)) from the chords: exact at tiny and at near-opposite angles
        self._one_minus_cos = 0.5 * np.einsum("ij,ij->i", step, step)
        self._chord_sum = np.einsum("ij,ij->i", total, total)

    def _fraction(self, index: np.ndarray | None, fraction: np.ndarray) -> np.ndarray:
        return fraction

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        if _native.KERNELS == "c":  # one pass: no segment, fraction, gathered-row or norm arrays
            return _native.nlerp(self.keys, self._chord_sum, self._blow, self.times, t)
        return self._evaluate_reference(*_locate(self.times, t))

    def _evaluate_reference(self, index: np.ndarray | None, fraction: np.ndarray) -> np.ndarray:
        """The evaluation in numpy, at the located samples: the reference of the C kernel, and its fallback."""
        f = self._fraction(index, fraction)
        # |(1 - f) p + f q|^2 = (1 - 2 f)^2 + f (1 - f) |p + q|^2 for unit p, q: a sum of two
        # non-negative terms (no cancellation), a few scalar operations per sample; f = 0 and
        # f = 1 give the keys exactly.
        g = 1 - f
        inverse_norm = 1 / np.sqrt((g - f) ** 2 + (f * g) * _take(self._chord_sum, index))
        out: np.ndarray = (g * inverse_norm)[:, None] * _take(self.keys[:-1], index)
        out += (f * inverse_norm)[:, None] * _take(self.keys[1:], index)
        return out


class _NlerpBlow(_Nlerp):
    method = "nlerp_blow"

    def _prepare(self) -> None:
        super()._prepare()
        self._k = self._blow = blow_coefficient(self._one_minus_cos)

    def _fraction(self, index: np.ndarray | None, fraction: np.ndarray) -> np.ndarray:
        k = _take(self._k, index)
        corrected: np.ndarray = fraction + k * fraction * (fraction - 1) * (2 * fraction - 1)
        return corrected
