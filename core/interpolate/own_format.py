"""lerp: component-wise interpolation in the keyframes' own format, driven by each format's ``LerpRule``.

The format table (``core._codec.FORMATS``) gives each format a
:class:`core._table.LerpRule`; ``core._codec.lerp_values`` turns the
keyframes' values into raw rows by it and calls :func:`lerp_rows`, which
lerps the rows and projects them back to rotations with the rule's
``project`` (one of the projections below). It cannot work on hub
rotations, so ``make_interpolator`` refuses it.

* Angle columns move by their wrapped difference in (-pi, pi], so 30 -> 390
  degrees does not spin; they are not wrapped afterwards.
* A rule with ``hub`` set (quaternions, complex numbers) is exactly ``nlerp``.
* A ``double_cover`` (spinors) is flipped into the hemisphere of the row
  before it with ``path='shortest'``; with ``'direct'``, opposite rows are refused.
"""

from __future__ import annotations

from math import isqrt

import numpy as np
import numpy.typing as npt

from .._arrays import row_norms, wrap_angle
from .._errors import InterpolationError
from .._table import LerpRule
from ._base import (
    _check_keyframe_times,
    _check_path,
    _check_sample_times,
    _check_values,
    _locate,
    _normalise_lerp,
    _number,
    _refuse_opposite,
    _shortest_signs,
    _take,
)
from .geodesic import _quarter_turn
from .nlerp import _Nlerp


def lerp_rows(
    rule: LerpRule,
    rows: np.ndarray,
    angles: np.ndarray,
    times: npt.ArrayLike,
    t: npt.ArrayLike,
    *,
    path: str = "shortest",
    what: str = "lerp values",
) -> np.ndarray:
    """Lerp raw keyframe rows component-wise, then project them back to rotations by ``rule``.

    Parameters
    ----------
    rule : LerpRule
        The format's rule: its projection, whether the rows are the hub (nlerp), whether they are a double cover.
    rows : array-like, shape (K, W)
        One raw row per keyframe (angles in radians, matrices for column vectors, flattened).
    angles : ndarray of bool, shape (W,)
        The columns that are angles, stepped by their wrapped difference.
    times, t : array-like
        Keyframe times (K,), finite and strictly increasing; sample times (M,) within them.
    path : {'shortest', 'direct'}
        For double covers.
    what : str
        Names the rows in errors (``"euler values"``).

    Returns
    -------
    ndarray, shape (M, W)
        The lerped rows, each a rotation of the format (the caller decodes them).

    Raises
    ------
    InterpolationError
        Bad times or rows; a lerp that passes within DEGENERATE_TOLERANCE of
        zero where it must be normalised (naming the sample time), or opposite
        keys for nlerp; a lerp that overflows, naming the first keyframe of its segment.
    """
    _check_path(path)
    key_times = _check_keyframe_times(times)
    width = np.shape(rows)[1] if np.ndim(rows) == 2 else 0
    values = _check_values(rows, (width,), key_times.shape[0], what)
    if rule.hub is not None:
        return _Nlerp(key_times, values, dimension=rule.hub, path=path)(t)
    samples = _check_sample_times(t, key_times[0], key_times[-1])
    if rule.double_cover:
        values = _signed(values, key_times, path, what)
    out = _lerp(values, angles, key_times, samples)
    if rule.project is None or out.shape[0] == 0:  # no samples: nothing to project (row_norms needs a row)
        return out
    return rule.project(out, samples)


def _signed(rows: np.ndarray, key_times: np.ndarray, path: str, what: str) -> np.ndarray:
    """Rows flipped into the hemisphere of the one before (``shortest``), or checked not opposite (``direct``)."""
    if path == "shortest":
        flipped: np.ndarray = rows * _shortest_signs(rows)[:, None]
        return flipped
    _refuse_opposite(
        rows,
        key_times,
        f"consecutive {what} that are not opposite with path='direct'",
        "v and -v at keyframes {i} and {j}",
    )
    return rows


def _lerp(rows: np.ndarray, angles: np.ndarray, key_times: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """The rows lerped at each sample time, angle columns by their wrapped difference."""
    index, fraction = _locate(key_times, samples)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below, naming its keyframes
        steps = rows[1:] - rows[:-1]
        if angles.any():
            steps[:, angles] = wrap_angle(steps[:, angles])
        out: np.ndarray = fraction[:, None] * _take(steps, index)
        out += _take(rows[:-1], index)
    overflow = ~np.isfinite(out).all(axis=1)
    if overflow.any():
        i = int(np.argmax(overflow))
        k = 0 if index is None else int(index[i])
        raise InterpolationError(
            f"Expected keyframe values whose lerp fits a 64-bit float, got an overflow between keyframes {k} and "
            f"{k + 1} at t = {_number(samples[i])}",
            field="keyframes",
            index=k,
        )
    return out


# Projections: lerped rows (M, W) and their sample times -> rotations of the format.


def unit_rows(rows: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """Each row divided by its norm; never near zero for a double cover, whose opposite rows were flipped or refused."""
    unit: np.ndarray = rows / row_norms(rows)[:, None]
    return unit


def unit_axis(rows: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """Rows (x, y, z, angle) with the axis normalised, refusing an axis lerped through zero."""
    rows[:, :3] = _normalise_lerp(rows[:, :3], samples, "a lerped axis that can be normalised", "an axis")
    return rows


def gram_schmidt(rows: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """Flattened d x d matrices orthonormalised by Gram-Schmidt on the columns, the last column completed with
    the positive orientation; (near-)singular lerps are refused, naming the sample time."""
    d = isqrt(rows.shape[1])
    m = rows.reshape(-1, d, d)
    expected = "a lerped matrix that Gram-Schmidt can orthonormalise"
    first = _normalise_lerp(m[:, :, 0], samples, expected, "a first column")
    if d == 2:
        return np.stack([first, _quarter_turn(first)], axis=2).reshape(rows.shape)
    second = m[:, :, 1] - np.einsum("ij,ij->i", first, m[:, :, 1])[:, None] * first
    second = _normalise_lerp(second, samples, expected, "a second column residual")
    return np.stack([first, second, np.cross(first, second)], axis=2).reshape(rows.shape)


__all__ = ["gram_schmidt", "lerp_rows", "unit_axis", "unit_rows"]
