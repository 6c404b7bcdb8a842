"""The interpolators' base class and the checks every method shares.

:class:`Interpolator` validates the keyframes once when built (times, key
shapes, the ``path`` flips) and, when called, validates the sample times and
evaluates them in blocks. The helpers here locate samples in their segments
and refuse the keys for which a lerp passes through zero.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .. import _native
from .._arrays import row_norms
from .._errors import InterpolationError

PATHS = ("shortest", "direct")

#: Refuse lerps that come within this length of zero (see the package docstring).
DEGENERATE_TOLERANCE = 1e-9

# Samples evaluated per pass by every interpolator: their temporaries (a few
# arrays of _CHUNK rows) stay in cache, and memory stays bounded.
_CHUNK = 1 << 16


def _number(x: float) -> str:
    """Shortest text of a float: 1.0 -> '1', 0.25 -> '0.25'."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


# ---------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------


def _check_keyframe_times(times: npt.ArrayLike) -> np.ndarray:
    try:
        t = np.asarray(times, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InterpolationError(
            f"Expected keyframe times to be numbers, got {type(times).__name__}", field="keyframes"
        ) from exc
    if t.ndim != 1:
        raise InterpolationError(f"Expected keyframe times of shape (K,), got shape {t.shape}", field="keyframes")
    if t.shape[0] < 2:
        raise InterpolationError(f"Expected at least 2 keyframes, got {t.shape[0]}", field="keyframes")
    finite = np.isfinite(t)
    if not finite.all():
        i = int(np.argmax(~finite))
        raise InterpolationError(
            f"Expected finite keyframe times, got {_number(t[i])} at index {i}", field="keyframes", index=i
        )
    rising = t[1:] > t[:-1]
    if not rising.all():
        i = int(np.argmax(~rising)) + 1
        raise InterpolationError(
            f"Expected strictly increasing keyframe times, got {_number(t[i])} after {_number(t[i - 1])} at index {i}",
            field="keyframes",
            index=i,
        )
    with np.errstate(over="ignore"):
        span = t[-1] - t[0]
    if not np.isfinite(span):  # finite times 3e308 apart: every fraction would be NaN or 0
        raise InterpolationError(
            f"Expected keyframe times whose span fits a 64-bit float, got {_number(t[0])} to {_number(t[-1])}: "
            "shift or scale the times",
            field="keyframes",
            index=t.shape[0] - 1,
        )
    return t


def _check_sample_times(t: npt.ArrayLike, first: float, last: float) -> np.ndarray:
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
        field="times",
        index=i,
    )


def _check_values(values: npt.ArrayLike, trailing: tuple[int, ...], count: int, what: str) -> np.ndarray:
    """Keyframe values as float64 of shape (count, *trailing), finite.

    Not :func:`as_batch`: that accepts a bare single value and raises
    ShapeError or NonFiniteError on the field it names, where keyframes need
    exactly one value per time and an InterpolationError on ``keyframes``.
    """
    try:
        v = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InterpolationError(
            f"Expected {what} to be numbers, got {type(values).__name__}", field="keyframes"
        ) from exc
    expected = (count, *trailing)
    if v.shape != expected:
        raise InterpolationError(
            f"Expected {what} of shape {expected} (one per keyframe time), got {v.shape}", field="keyframes"
        )
    finite = np.isfinite(v.reshape(count, -1)).all(axis=1)
    if not finite.all():
        i = int(np.argmax(~finite))
        raise InterpolationError(
            f"Expected finite {what}, got non-finite values at keyframe {i}", field="keyframes", index=i
        )
    return v


def _check_path(path: str) -> str:
    if path not in PATHS:
        raise InterpolationError(
            f"Expected `path` to be one of {', '.join(map(repr, PATHS))}, got {path!r}", field="path"
        )
    return path


# ---------------------------------------------------------------------------
# Segments and signs
# ---------------------------------------------------------------------------


def _locate(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """Segment index (or None when there is one segment) and fraction in [0, 1] of each sample time."""
    if _native.KERNELS == "c":  # one pass, a binary search a sample
        return _native.locate(times, t)
    return _locate_reference(times, t)


def _locate_reference(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """``_locate`` in numpy: the reference of the C kernel, and its fallback."""
    if times.shape[0] == 2:
        return None, (t - times[0]) / (times[1] - times[0])
    index = np.searchsorted(times, t, side="right") - 1
    np.clip(index, 0, times.shape[0] - 2, out=index)
    start = times[index]
    return index, (t - start) / (times[index + 1] - start)


def _take(rows: np.ndarray, index: np.ndarray | None) -> np.ndarray:
    return rows[:1] if index is None else rows[index]


def _shortest_signs(keys: np.ndarray) -> np.ndarray:
    """Signs (K,) that put each row of ``keys`` in the hemisphere of the (flipped) row before it."""
    dots = np.einsum("ij,ij->i", keys[1:], keys[:-1])
    return np.concatenate([[1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))])


def _refuse_opposite(keys: np.ndarray, times: np.ndarray, expected: str, got: str) -> None:
    """Refuse consecutive opposite keys (chord ``|k_i + k_i+1|`` at most DEGENERATE_TOLERANCE).

    The lerp between them passes through zero at the segment's midpoint, which
    the message names. ``got`` may use ``{i}`` and ``{j}`` for the keyframes.
    """
    chord = row_norms(keys[1:] + keys[:-1])
    bad = chord <= DEGENERATE_TOLERANCE
    if bad.any():
        i = int(np.argmax(bad))
        middle = times[i] + (times[i + 1] - times[i]) / 2
        raise InterpolationError(
            f"Expected {expected}, got {got.format(i=i, j=i + 1)}: the lerp passes through zero at "
            f"t = {_number(middle)}",
            field="keyframes",
            index=i + 1,
        )


def _normalise_lerp(rows: np.ndarray, t: np.ndarray, expected: str, got: str) -> np.ndarray:
    """Normalise lerped rows, refusing any of length at most DEGENERATE_TOLERANCE, naming its sample time."""
    n = row_norms(rows)
    bad = n <= DEGENERATE_TOLERANCE
    if bad.any():
        i = int(np.argmax(bad))
        raise InterpolationError(
            f"Expected {expected}, got {got} of length {n[i]:.3g} at t = {_number(t[i])} (index {i})",
            field="times",
            index=i,
        )
    unit: np.ndarray = rows / n[:, None]
    return unit


# ---------------------------------------------------------------------------
# The base class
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
        See the package docstring.
    """

    method = ""

    def __init__(self, times: npt.ArrayLike, keys: npt.ArrayLike, *, dimension: int, path: str = "shortest") -> None:
        if dimension not in (2, 3):
            raise InterpolationError(f"Expected `dimension` to be 2 or 3, got {dimension!r}", field="dimension")
        self.dimension = dimension
        self.path = _check_path(path)
        self.times = _check_keyframe_times(times)
        width = 4 if dimension == 3 else 2
        what = "quaternion keys (w, x, y, z)" if dimension == 3 else "complex keys (cos, sin)"
        rows = _check_values(keys, (width,), self.times.shape[0], what)
        if dimension == 3 and path == "shortest":
            rows = rows * _shortest_signs(rows)[:, None]
        self.keys = rows
        self._prepare()

    def _prepare(self) -> None:
        raise NotImplementedError

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    #: True where ``_evaluate`` with the C kernels is one pass from the sample times to the reply, with no
    #: temporary the size of the batch: it then takes every sample at once, which lets core._native cut a large
    #: batch across threads, and writes the reply with no copy.
    _one_pass = False

    def __call__(self, t: npt.ArrayLike) -> np.ndarray:
        """Unit hub rotations, shape (M, 4) or (M, 2), at the sample times ``t`` (M,)."""
        samples = _check_sample_times(t, self.times[0], self.times[-1])
        if samples.shape[0] <= _CHUNK or (self._one_pass and _native.KERNELS == "c"):
            return self._evaluate(samples) if samples.size else np.empty((0, self.keys.shape[1]))
        out = np.empty((samples.shape[0], self.keys.shape[1]))
        for begin in range(0, samples.shape[0], _CHUNK):  # blocks of samples: temporaries stay in cache, memory bounded
            out[begin : begin + _CHUNK] = self._evaluate(samples[begin : begin + _CHUNK])
        return out

    def __repr__(self) -> str:
        return (
            f"Interpolator(method={self.method!r}, dimension={self.dimension}, "
            f"keyframes={self.times.shape[0]}, times=[{_number(self.times[0])}, {_number(self.times[-1])}], "
            f"path={self.path!r})"
        )

    def _refuse_opposite_direct(self) -> None:
        """3D with path='direct': consecutive q, -q would be a full turn about an undefined axis."""
        if self.dimension == 3 and self.path == "direct":
            chord = row_norms(self.keys[1:] + self.keys[:-1])
            bad = chord <= DEGENERATE_TOLERANCE
            if bad.any():
                i = int(np.argmax(bad))
                raise InterpolationError(
                    f"Expected consecutive keyframes whose quaternions are not opposite with path='direct', "
                    f"got q and -q at keyframes {i} and {i + 1} (a full turn about an undefined axis)",
                    field="keyframes",
                    index=i + 1,
                )
