"""Operations on rotations of either dimension, on the hub representation.

The hub is a unit quaternion ``(w, x, y, z)`` per row (N, 4) in 3D and a unit
complex number ``(re, im)`` per row (N, 2) in 2D. Every function takes
batches; a batch of length 1 broadcasts against a batch of length N.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from . import _native, _one
from ._arrays import as_batch, first_index, row_norms, same_length, unit_rows
from ._errors import DimensionError, InvalidRotationError, RotationError, ShapeError
from ._planar import (
    complex_conjugate,
    complex_distance,
    complex_from_two_vectors,
    complex_mean,
    complex_multiply,
    random_complex,
    rotate_points,
)
from ._quaternion import (
    quaternion_conjugate,
    quaternion_distance,
    quaternion_mean,
    quaternion_multiply,
    quaternions_equal,
    random_quaternions,
    rotate_vectors,
)

DIMENSIONS = (2, 3)


def hub_width(dimension: int) -> int:
    """Columns of the hub array: 4 for a 3D quaternion, 2 for a 2D complex number."""
    return 4 if dimension == 3 else 2


def _check_dimension(dimension: int) -> int:
    if dimension not in DIMENSIONS:
        raise DimensionError(f"Expected a dimension of 2 or 3, got {dimension!r}", field="dimension")
    return dimension


def check_members(members: Sequence[np.ndarray], noun: str, field: str) -> None:
    """A list to compose: not empty, and each member of length 1 (it broadcasts) or a common N."""
    if not members:
        raise ShapeError(f"Expected at least one {noun} to compose, got none", field=field)
    if len({m.shape[0] for m in members} - {1}) > 1:
        raise ShapeError(
            f"Expected every member to hold one {noun} or the same number N, got lengths "
            f"{[m.shape[0] for m in members]}",
            field=field,
        )


def compose(rotations: list[np.ndarray], dimension: int) -> np.ndarray:
    """Compose hub rotations applied in list order: ``rotations[0]`` first.

    In 3D the result is ``q_n ... q_2 q_1``. Each member has length 1 or a
    common N; length-1 members broadcast.
    """
    _check_dimension(dimension)
    check_members(rotations, "rotation", "rotations")
    multiply = quaternion_multiply if dimension == 3 else complex_multiply
    members = _fold_runs_of_one(rotations, multiply)
    product = members[0]
    for r in members[1:]:  # a loop over the members of the list, each a whole batch
        product = multiply(r, product)
    return product


#: Runs of at least this many one-rotation members are multiplied as a tree (``_fold_runs_of_one``).
FOLD_RUN = 16


def _fold_runs_of_one(
    rotations: list[np.ndarray], multiply: Callable[[np.ndarray, np.ndarray], np.ndarray]
) -> list[np.ndarray]:
    """``rotations`` with each run of ``FOLD_RUN`` or more one-rotation members replaced by its product, found by
    multiplying neighbours in pairs, all pairs of a level in one batch: log2(K) calls for a run of K, where one
    product after another took K (400,000 one-rotation members: 400,000 calls). The product is the same up to
    rounding, taken in another association, whose error grows with log2(K) rather than K."""
    if len(rotations) < FOLD_RUN:
        return rotations
    members: list[np.ndarray] = []
    start = 0
    for end in range(len(rotations) + 1):
        if end < len(rotations) and rotations[end].shape[0] == 1:
            continue
        if end - start >= FOLD_RUN:
            run = np.concatenate(rotations[start:end])  # row k applied k-th
            while run.shape[0] > 1:
                paired = multiply(run[1 : run.shape[0] - run.shape[0] % 2 : 2], run[0 : run.shape[0] - 1 : 2])
                run = np.concatenate([paired, run[-1:]]) if run.shape[0] % 2 else paired
            members.append(run)
        else:
            members.extend(rotations[start:end])
        if end < len(rotations):
            members.append(rotations[end])
        start = end + 1
    return members


def inverse(rotation: np.ndarray, dimension: int) -> np.ndarray:
    """Inverse rotations: the conjugate, in either dimension."""
    return quaternion_conjugate(rotation) if _check_dimension(dimension) == 3 else complex_conjugate(rotation)


def check_vectors(vectors: npt.ArrayLike, dimension: int, name: str = "vectors") -> tuple[np.ndarray, bool]:
    """Validate vectors of the rotation's dimension: shape (d,) or (N, d), finite."""
    return as_batch(vectors, (_check_dimension(dimension),), name)


def apply(rotation: np.ndarray, vectors: np.ndarray, dimension: int) -> np.ndarray:
    """Rotate vectors (N, d): one rotation with N vectors, N with N, or N with one."""
    same_length("rotation", rotation, "vectors", vectors)
    three = _check_dimension(dimension) == 3
    if three and rotation.shape[0] == 1 and vectors.shape[0] == 1 and vectors.dtype == np.float64:
        one = _one.rotate(rotation, vectors)  # one rotation, one vector: Python floats
        if one is not None:
            return one
    rotate = rotate_vectors if three else rotate_points
    # Components near the float limit overflow a sum and leave an inf or NaN in the output, as does a
    # non-finite input: the C kernel sees that in its one pass; otherwise the output's sum of squares does,
    # in one BLAS pass (it also overflows for finite components above 1e154: those few take the careful
    # path below, which is right for them too).
    if _native.KERNELS == "c":
        rotated, finite = (_native.rotate if three else _native.rotate_points)(rotation, vectors)
        if finite:
            return rotated
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            rotated = rotate(rotation, vectors)
            flat = rotated.ravel(order="K")  # a view, in memory order
            if np.isfinite(np.dot(flat, flat)):
                return rotated
    scale = row_norms(vectors)  # rotate unit vectors, then scale back: no sum overflows
    rescaled: np.ndarray = rotate(rotation, vectors / np.where(scale > 0, scale, 1.0)[:, None]) * scale[:, None]
    return rescaled


def distance(a: np.ndarray, b: np.ndarray, dimension: int) -> np.ndarray:
    """Geodesic angle in [0, pi] between rotations ``a`` and ``b``, in radians."""
    same_length("a", a, "b", b)
    return quaternion_distance(a, b) if _check_dimension(dimension) == 3 else complex_distance(a, b)


def mean(rotation: np.ndarray, dimension: int, weights: npt.ArrayLike | None = None) -> np.ndarray:
    """Chordal L2 mean of a batch, optionally weighted. Shape (1, width), a unit quaternion or complex number.

    ``weights`` hold one finite, non-negative number per rotation, not all
    zero; each of those is refused naming the field ``weights`` (and the
    first offending index). Only their ratios count: any finite scale, 1e308
    or subnormal, gives the mean of equal weights. A mean that is not unique
    (the identity and a half turn, equally weighted) raises
    InvalidRotationError on the field ``rotation``.
    """
    w = None
    if weights is not None:
        w, _ = as_batch(weights, (), "weights")
        if w.shape[0] != rotation.shape[0]:
            raise ShapeError(
                f"Expected one weight per rotation ({rotation.shape[0]}), got {w.shape[0]} weights", field="weights"
            )
        negative = w < 0
        if negative.any():
            i = first_index(negative)
            raise InvalidRotationError(f"Expected non-negative weights, got {w[i]:g}", field="weights", index=i)
        if not (w > 0).any():
            raise InvalidRotationError("Expected at least one positive weight, got all zero", field="weights")
    if _check_dimension(dimension) == 3:
        return quaternion_mean(rotation, w)
    return complex_mean(rotation, w)


#: The largest seed of :func:`random`: a signed 64-bit integer, which every client language holds.
MAX_SEED = 2**63 - 1


def random(count: int, dimension: int, seed: int | None = None) -> np.ndarray:
    """``count`` uniformly distributed rotations, hub rows (N, 4) or (N, 2), from numpy's PCG64 seeded by ``seed``.

    3D: unit quaternions uniform on the 3-sphere, so rotations uniform on SO(3) (the Haar measure; the
    rotation angle has the density (1 - cos t) / pi on [0, pi] and the axis is uniform on the sphere).
    2D: a uniform angle. The same seed, count and dimension give the same rotations, in any process;
    ``seed=None`` takes fresh entropy from the operating system. The stream is that of numpy's
    ``Generator`` (``standard_normal``, ``uniform``) on PCG64, which numpy's policy (NEP 19) lets a new
    numpy version change, so a seed reproduces rotations under one numpy version.
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ShapeError(f"Expected a count of at least 1, got {count!r}", field="count")
    if seed is not None and (
        isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED
    ):
        raise RotationError(f"Expected a seed from 0 to {MAX_SEED} (MAX_SEED), got {seed!r}", field="seed")
    return random_quaternions(count, seed) if _check_dimension(dimension) == 3 else random_complex(count, seed)


def equal(a: np.ndarray, b: np.ndarray, dimension: int, *, atol: float = 1e-9) -> np.ndarray:
    """True where ``a`` and ``b`` are the same rotation; in 3D up to the double cover (q ~ -q)."""
    same_length("a", a, "b", b)
    if _check_dimension(dimension) == 3:
        return quaternions_equal(a, b, atol=atol)
    same: np.ndarray = np.all(np.abs(a - b) <= atol, axis=1)
    return same


def _unit_vectors(vectors: np.ndarray, name: str) -> np.ndarray:
    unit, norm = unit_rows(vectors)
    zero = norm == 0
    if zero.any():
        i = first_index(zero)
        raise InvalidRotationError(f"Expected a non-zero `{name}` vector, got |{name}| = 0", field=name, index=i)
    return unit


def _perpendicular_unit_vector(u: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit ``u`` (N, 3): ``u x e_k`` normalised,
    with ``e_k`` the coordinate axis of the smallest ``|u_k|`` (the first, on ties)."""
    basis = np.eye(3)[np.argmin(np.abs(u), axis=1)]
    p = np.cross(u, basis)
    unit: np.ndarray = p / row_norms(p, rescale=False)[:, None]
    return unit


def from_two_vectors(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The smallest rotation taking the direction of ``source`` onto that of ``target``.

    Vectors (N, d) with d = 2 or 3, non-zero; either batch may have length 1.
    3D: Melax's half-way construction (Game Programming Gems 1): with unit
    ``u, v`` and ``h = u + v``, ``q`` is ``(u . h, u x h)`` normalised. ``h``
    is formed before any product (exactly, when ``v`` is near ``-u``), and
    ``u . h`` is taken as ``|h|^2 / 2``, its value for unit vectors: the dot
    product itself would carry the 1e-16 norm error of ``u`` and ``v``, which
    near antiparallel is all of ``w``. For the same reason, when ``h`` is the
    shorter of ``h`` and ``d = u - v`` (past a right angle) only its part
    perpendicular to ``d`` counts (in exact arithmetic ``h . d = 0``). So
    pairs within 1e-9 of parallel or antiparallel keep full precision.
    Antiparallel vectors (exactly, or up to rounding so that ``u x h`` is
    zero or below 1e-150, as for ``(1, 1, 1)`` and ``(-3, -3, -3)``) give a turn of pi about
    the axis ``u x e_k`` normalised, ``e_k`` being the coordinate axis along
    which ``u`` is smallest. Returns hub rows (N, 4) or (N, 2).
    """
    same_length("source", source, "target", target)
    if source.shape[1] != target.shape[1]:
        raise DimensionError(
            f"Expected `source` and `target` of one dimension, got {source.shape[1]} and {target.shape[1]}",
            field="target",
        )
    u = _unit_vectors(source, "source")
    v = _unit_vectors(target, "target")
    if u.shape[1] == 2:
        return complex_from_two_vectors(u, v)
    u, v = np.broadcast_arrays(u, v)
    h = u + v
    d = u - v
    hh = np.einsum("ij,ij->i", h, h)
    dd = np.einsum("ij,ij->i", d, d)
    hd = np.einsum("ij,ij->i", h, d)
    past_right_angle = hh < dd
    along = np.where(past_right_angle, hd * hd / np.where(past_right_angle, dd, 1.0), 0.0)
    q = np.empty((u.shape[0], 4))
    q[:, 0] = 0.5 * np.maximum(hh - along, 0.0)
    q[:, 1:] = np.cross(u, h)
    norm = row_norms(q, rescale=False)
    # antiparallel up to rounding: h lies along d (or is zero, or subnormal), so
    # u x h vanishes or underflows and nothing defines the axis; w alone would
    # read as the identity. Below 1e-150 the documented axis is as good as any.
    opposite = past_right_angle & (np.einsum("ij,ij->i", q[:, 1:], q[:, 1:]) < 1e-300)
    if opposite.any():
        q[opposite, 0] = 0.0
        q[opposite, 1:] = _perpendicular_unit_vector(u[opposite])
        norm[opposite] = 1.0
    unit: np.ndarray = q / norm[:, None]
    return unit
