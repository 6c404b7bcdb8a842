"""Array plumbing shared by every format: batch shapes, finiteness, units.

Conventions: a single rotation is a batch of one. Public functions accept
either the bare shape (for example ``(4,)``) or a batch ``(N, 4)``; internally
everything is ``(N, ...)`` and the single flag restores the caller's shape.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from . import _native
from ._errors import ConventionError, NonFiniteError, ShapeError

#: Default tolerance on unit norms (``| |q| - 1 |``) and on orthogonality
#: (Frobenius norm of ``M^T M - I``). Inputs within it are projected exactly.
DEFAULT_TOLERANCE = 1e-6

UNITS = ("rad", "deg")

#: Below this many rows numpy's fixed cost per call outweighs its cost per element: the fewest calls win.
SMALL_BATCH = 64


def _shape_text(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def as_batch(
    value: npt.ArrayLike, trailing: tuple[int, ...], name: str, *, finite: bool = True
) -> tuple[np.ndarray, bool]:
    """Return ``(array of shape (N, *trailing), single)`` as float64.

    Refuses other shapes, empty batches and (unless ``finite`` is False: the caller checks) non-finite values.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(
            f"Expected `{name}` to be numbers of shape {_shape_text(trailing)} "
            f"or (N, {', '.join(map(str, trailing))}), got {type(value).__name__}",
            field=name,
        ) from exc
    if arr.shape == trailing:
        arr = arr.reshape((1, *trailing))
        single = True
    elif arr.ndim == len(trailing) + 1 and arr.shape[1:] == trailing:
        single = False
        if arr.shape[0] == 0:
            raise ShapeError(f"Expected `{name}` to hold at least one rotation, got an empty batch", field=name)
    else:
        batch = "(N" + "".join(f", {t}" for t in trailing) + ")"
        raise ShapeError(
            f"Expected `{name}` to have shape {_shape_text(trailing)} or {batch}, got {_shape_text(arr.shape)}",
            field=name,
        )
    if finite:
        require_finite(arr, name)
    return arr, single


def require_finite(arr: np.ndarray, name: str) -> None:
    """Raise NonFiniteError naming the first batch index that holds NaN or an infinity."""
    if _native.all_finite(arr):  # one pass and no temporary; numpy below finds the culprit
        return
    finite = np.isfinite(arr)
    if not finite.all():
        bad = ~finite.reshape(arr.shape[0], -1).all(axis=1) if arr.ndim else ~finite
        index = int(np.argmax(bad)) if arr.ndim else None
        value = arr.reshape(arr.shape[0], -1)[index][~finite.reshape(arr.shape[0], -1)[index]][0] if arr.ndim else arr
        raise NonFiniteError(f"Expected finite numbers in `{name}`, got {value}", field=name, index=index)


def sum_squares(rows: np.ndarray) -> np.ndarray:
    """Sum of the squares of each row (N, k), added in index order, ``((r0^2 + r1^2) + r2^2) + r3^2``; inf where
    it overflows.

    The C kernels and the one-rotation path add them in this order too, so a norm, and whether it is within a
    tolerance, does not depend on the path a row takes or on the batch it comes in. (numpy's einsum and BLAS add
    three or four squares in other orders, which differ by an ulp in a quarter to a third of rows.)
    """
    sums: np.ndarray
    with np.errstate(over="ignore"):  # callers check for inf
        squares = np.square(rows)
        if rows.shape[0] < SMALL_BATCH:  # numpy adds fewer than 8 numbers along a row one after another
            sums = np.add.reduce(squares, axis=1)
            return sums
        sums = squares[:, 0] + squares[:, 1] if rows.shape[1] > 1 else squares[:, 0].copy()
        for k in range(2, rows.shape[1]):
            sums += squares[:, k]
    return sums


def row_norms(rows: np.ndarray, *, rescale: bool = True) -> np.ndarray:
    """Euclidean norm of each row of ``rows`` (N, ...), over all its other axes.

    The plain ``sqrt(sum(x^2))`` overflows above about 1e154 and underflows
    below 1e-154; with ``rescale`` such rows are rescaled by their largest
    component first, so finite input never overflows or underflows. Without
    it the norm is the plain one, for rows known to be of moderate size (unit
    quaternions, normalised vectors) or whose extremes the caller handles: it
    saves the two reductions that look for extremes.
    """
    if rows.ndim != 2:
        rows = rows.reshape(rows.shape[0], -1)
    # up to 4 components (vectors, complex numbers, quaternions) in sum_squares' order; more (matrices) by einsum
    norm: np.ndarray = np.sqrt(sum_squares(rows) if rows.shape[1] <= 4 else np.einsum("ij,ij->i", rows, rows))
    if not rescale or norm.size == 0:
        return norm
    if norm.max() < 1e150 and norm.min() >= 1e-150:  # the common case: two reductions, no temporaries
        return norm
    extreme = ~(norm < 1e150) | (norm < 1e-150)
    if extreme.any():
        sub = rows[extreme]
        scale = np.abs(sub).max(axis=1)
        safe = np.where(scale > 0, scale, 1.0)
        scaled = sub / safe[:, None]
        with np.errstate(over="ignore"):  # a norm beyond the float range is inf, for the caller to refuse
            norm[extreme] = scale * row_norms(scaled, rescale=False)
    return norm


def unit_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each row (N, k) divided by its norm, and the norms; rows of norm 0 stay 0.

    Rows of extreme norm are scaled by their largest component first, so even
    a norm beyond the float range (reported as inf) leaves a finite direction.
    """
    norm = row_norms(rows, rescale=False)
    extreme = ~(norm < 1e150) | (norm < 1e-150)
    if not extreme.any():
        return rows / norm[:, None], norm
    norm = row_norms(rows)
    scale = np.abs(rows).max(axis=1)
    scaled = rows / np.where(scale > 0, scale, 1.0)[:, None]
    scaled_norm = row_norms(scaled, rescale=False)
    return scaled / np.where(scaled_norm > 0, scaled_norm, 1.0)[:, None], norm


def first_index(mask: np.ndarray) -> int:
    """Index of the first True entry of a boolean mask (which must have one)."""
    return int(np.argmax(mask))


def check_unit(unit: str) -> str:
    if unit not in UNITS:
        raise ConventionError(f"Expected `unit` to be one of {', '.join(map(repr, UNITS))}, got {unit!r}", field="unit")
    return unit


def to_radians(angles: np.ndarray, unit: str) -> np.ndarray:
    """Angles in ``unit`` ('rad' or 'deg') to radians."""
    return np.deg2rad(angles) if check_unit(unit) == "deg" else angles


def from_radians(angles: np.ndarray, unit: str) -> np.ndarray:
    """Angles in radians to ``unit`` ('rad' or 'deg')."""
    return np.rad2deg(angles) if check_unit(unit) == "deg" else angles


def wrap_angle(angles: np.ndarray) -> np.ndarray:
    """Wrap radians into the half-open interval (-pi, pi].

    ``atan2`` can return exactly -pi (for a -0.0 imaginary part); that value
    is the same rotation as +pi and is mapped there, so output never repeats.
    """
    inside = (angles > -np.pi) & (angles <= np.pi)
    if inside.all():  # the common case (atan2 output): no arithmetic, no rounding
        return angles
    wrapped = np.remainder(angles + np.pi, 2 * np.pi) - np.pi
    wrapped = np.where(wrapped <= -np.pi, np.pi, wrapped)
    return np.where(inside, angles, wrapped)


def same_length(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray) -> None:
    """Refuse two batches whose lengths differ and are not one (which broadcasts)."""
    if a.shape[0] != b.shape[0] and a.shape[0] != 1 and b.shape[0] != 1:
        raise ShapeError(
            f"Expected `{name_a}` and `{name_b}` to hold the same number of items or one of them a single item, "
            f"got {a.shape[0]} and {b.shape[0]}",
            field=name_b,
        )


#: Rows per block of the element-wise kernels. A block's inputs, outputs and
#: temporaries (a few dozen arrays of 2,048 floats) stay in the L2 cache, so a
#: batch of a million costs one pass over memory instead of one per operation.
#: It also keeps each block's small matrix products (2048 x 10 x 10) below
#: OpenBLAS's threading threshold (M N K <= 262,144): products that small run
#: slower threaded than on one thread.
BLOCK_ROWS = 2048
#: Rows per block of the kernels that hold few temporaries and make at most tiny
#: matrix products (4 x 4 by 4 x B, far below the threading threshold): norms,
#: scaling, signs, Euler angles. Larger blocks still fit the cache and cut the
#: per-block call overhead by four.
STREAM_BLOCK_ROWS = 8192


def row_blocks(n: int, size: int = BLOCK_ROWS) -> list[slice]:
    """Slices covering rows ``0 .. n`` in blocks of ``size`` (default :data:`BLOCK_ROWS`).

    Kernels loop over these blocks, each a whole vectorised batch; no Python
    loop ever runs over single rotations, and one rotation is one block.
    """
    if n <= size:
        return [slice(0, n)]
    return [slice(start, min(start + size, n)) for start in range(0, n, size)]


def cos_sin(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine of ``angles`` from one tangent of the half angle.

    With ``t = tan(a/2)``: ``cos a = (1 - t^2) / (1 + t^2)``, ``sin a = 2 t / (1 + t^2)``.
    NumPy's tangent is vectorised and its cosine and sine are not (figures in
    docs/benchmarks.md), and the results agree with them to a few ulps at every
    angle, with ``cos^2 + sin^2 = 1`` to a few ulps.
    """
    if angles.size < SMALL_BATCH:  # a few angles: two calls beat seven
        return np.cos(angles), np.sin(angles)
    t = np.tan(angles * 0.5)
    t2 = t * t
    inv = 1 / (1 + t2)
    cos = (1 - t2) * inv
    inv *= 2
    inv *= t
    return cos, inv


def scale_columns(rows: np.ndarray, scale: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out[:, k] = rows[:, k] * scale`` column by column.

    Within a block this beats the broadcast ``rows * scale[:, None]``, whose
    inner loop runs over the 3 or 4 columns of each row; for a few rows the
    single broadcast call is the cheaper.
    """
    if rows.shape[0] < SMALL_BATCH:
        np.multiply(rows, scale[:, None], out=out)
        return out
    for k in range(rows.shape[1]):  # a loop over the columns, not over rotations
        np.multiply(rows[:, k], scale, out=out[:, k])
    return out
