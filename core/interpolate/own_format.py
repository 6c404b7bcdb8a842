"""lerp: component-wise interpolation in the keyframes' own format.

The values are lerped as raw numbers of their format (see :func:`lerp_values`
for each format's rule), then projected back to rotations. It cannot work on
hub rotations, so :func:`make_interpolator` refuses it.
"""

from __future__ import annotations

import numpy as np

from .._arrays import row_norms, wrap_angle
from .._errors import InterpolationError
from ._base import (_check_keyframe_times, _check_path, _check_sample_times, _check_values, _locate, _normalise_lerp,
                    _number, _refuse_opposite, _shortest_signs, _take)
from .geodesic import _quarter_turn
from .nlerp import _Nlerp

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
    key_times, v = _check_lerp_keyframes(format_name, values, times, path)
    if format_name in ("quaternion", "complex_2d"):
        return _Nlerp(key_times, v, dimension=3 if format_name == "quaternion" else 2, path=path)(t)
    samples = _check_sample_times(t, key_times[0], key_times[-1])
    flat = v.reshape(key_times.shape[0], -1)
    if format_name == "spinor_2d":
        flat = _signed_spinors(flat, key_times, path)
    rows = _project(format_name, _lerp_rows(format_name, flat, key_times, samples), samples)
    return rows.reshape(samples.shape[0], *LERP_SHAPES[format_name])


def _check_lerp_keyframes(format_name: str, values, times, path: str) -> tuple[np.ndarray, np.ndarray]:
    """The checked keyframe times (K,) and values (K, ...) of :func:`lerp_values`."""
    if format_name not in LERP_SHAPES:
        raise InterpolationError(
            f"Expected a format to lerp, one of {', '.join(map(repr, LERP_FORMATS))}, got {format_name!r}",
            field="format")
    _check_path(path)
    key_times = _check_keyframe_times(times)
    v = _check_values(values, LERP_SHAPES[format_name], key_times.shape[0], f"{format_name} values")
    return key_times, v


def _signed_spinors(flat: np.ndarray, key_times: np.ndarray, path: str) -> np.ndarray:
    """Spinor rows flipped into the hemisphere of the one before (``shortest``), or checked not opposite."""
    if path == "shortest":
        return flat * _shortest_signs(flat)[:, None]
    _refuse_opposite(flat, key_times, "consecutive spinors that are not opposite with path='direct'",
                     "s and -s at keyframes {i} and {j}")
    return flat


def _lerp_rows(format_name: str, flat: np.ndarray, key_times: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """The flattened values lerped at each sample time, angle columns by their wrapped difference."""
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
    return rows


def _project(format_name: str, rows: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """Lerped rows back to rotations: the unit parts normalised, matrices orthonormalised."""
    if rows.shape[0] == 0:  # no samples; row_norms needs at least one row
        return rows
    if format_name == "spinor_2d":
        return rows / row_norms(rows)[:, None]  # never near zero: opposite spinors were flipped or refused
    if format_name == "axis_angle":
        rows[:, :3] = _normalise_lerp(rows[:, :3], samples, "a lerped axis that can be normalised", "an axis")
    elif format_name in ("matrix", "matrix_2d"):
        rows = _gram_schmidt(rows.reshape(-1, *LERP_SHAPES[format_name]), samples)
    return rows


def _gram_schmidt(m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Orthonormalise the columns of lerped matrices (M, d, d) into rotations, refusing (near-)singular ones."""
    expected = "a lerped matrix that Gram-Schmidt can orthonormalise"
    first = _normalise_lerp(m[:, :, 0], t, expected, "a first column")
    if m.shape[1] == 2:
        return np.stack([first, _quarter_turn(first)], axis=2)
    second = m[:, :, 1] - np.einsum("ij,ij->i", first, m[:, :, 1])[:, None] * first
    second = _normalise_lerp(second, t, expected, "a second column residual")
    return np.stack([first, second, np.cross(first, second)], axis=2)
