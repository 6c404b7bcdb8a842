"""Coordinate frames as data: three letters, and the change of basis between two frames.

Conventions
-----------
* A frame is three letters, saying where +x, +y and +z point: ``F``/``B``
  (forward, back), ``L``/``R`` (left, right), ``U``/``D`` (up, down). ``FLU``
  is ROS's body frame (x forward, y left, z up), ``RUF`` Unity's.
* ``N``, ``E``, ``S``, ``W`` are aliases of ``F``, ``R``, ``B``, ``L``: a
  vehicle at zero yaw faces north, so its body frame FRD *is* NED and RFU
  *is* ENU. This is the reading of ROS-TCP-Connector's ``NED`` and ``ENU``
  coordinate spaces (NED x = Unity's forward, ENU x = Unity's right). A frame
  takes its horizontal letters from one family (``NED``, ``FRD``; not ``NRD``),
  as a mixed one is more likely a typo than a frame.
* Letters are upper case (any case is accepted); the letters given are kept
  (``NED`` stays ``NED``), frames compare by their basis.
* The basis ``E`` of a frame holds, in row i, the physical direction of axis
  i in the reference frame FLU: a signed permutation matrix. Its determinant
  is the handedness: +1 right-handed (``FLU``, ``RDF``, ``NED``), -1
  left-handed (``RUF``, ``FRU``).
* The change of basis from frame A to frame B is ``C = E_B E_A^T``: the
  coordinates of one physical point or direction map as ``p_B = C p_A``.
  A rotation (an operator on coordinates, ``p' = R p``) maps as
  ``R_B = C R_A C^T``, a proper rotation even when the handedness flips
  (``det C = -1``), since ``(-C) R (-C)^T = C R C^T``.
* On the hub quaternion, with ``P = det(C) C`` the proper part of C,
  ``R_B = P R_A P^T`` is conjugation by P: ``q_B = (w, P v)`` for
  ``q_A = (w, v)``. The vector part of a quaternion is an axial vector, so it
  picks up ``det C``; no matrix round trip is needed and it stays batched.
* The left-hand rule: the formulas of every format are the same in every
  frame, on coordinates. In a left-handed frame a positive angle about an
  axis therefore turns by the left-hand rule (clockwise seen from the axis's
  tip): Unity's 90 degrees about +y (up) takes forward to right. Changed to a
  right-handed frame, the same physical turn is a negative angle about up.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ._errors import ConventionError

#: Each letter: (axis of the reference frame FLU, sign), and its family (body or geographic; U/D in both).
_LETTERS: dict[str, tuple[int, int]] = {
    "F": (0, 1),
    "B": (0, -1),
    "L": (1, 1),
    "R": (1, -1),
    "U": (2, 1),
    "D": (2, -1),
    "N": (0, 1),
    "S": (0, -1),
    "W": (1, 1),
    "E": (1, -1),
}
_GEOGRAPHIC = frozenset("NESW")
_BODY = frozenset("FBLR")
#: What each physical axis is called, for error messages.
_AXIS_NAMES = ("forward/back (F/B, N/S)", "left/right (L/R, W/E)", "up/down (U/D)")
#: The letters of a frame, as the catalogue lists them.
FRAME_LETTERS: dict[str, str] = {
    "F": "forward",
    "B": "back",
    "L": "left",
    "R": "right",
    "U": "up",
    "D": "down",
    "N": "north (= F)",
    "E": "east (= R)",
    "S": "south (= B)",
    "W": "west (= L)",
}
_EXPECTED = (
    "Expected three letters naming different axes, each one of F/B (forward, back), L/R (left, right), U/D "
    "(up, down), or N/E/S/W (north = F, east = R, south = B, west = L)"
)


@dataclass(frozen=True)
class Frame:
    """A coordinate frame: its letters, and its basis in the reference frame FLU.

    ``basis`` (3, 3) holds in row i the direction of axis i in FLU, a signed
    permutation; ``handedness`` is its determinant, +1 (right-handed) or -1.
    """

    letters: str
    basis: np.ndarray

    @property
    def handedness(self) -> int:
        return int(round(float(np.linalg.det(self.basis))))

    @property
    def right_handed(self) -> bool:
        return self.handedness > 0


def check_axes(letters: object, *, field: str = "axes") -> str:
    """``letters`` in upper case after checking they name a frame; a :class:`ConventionError` naming them if not."""
    return frame_of(letters, field=field).letters


def frame_of(letters: object, *, field: str = "axes") -> Frame:
    """The :class:`Frame` of three letters (any case); a :class:`ConventionError` on ``field`` if they name none."""
    if not isinstance(letters, str):
        raise ConventionError(f"{_EXPECTED}, got {letters!r}", field=field)
    return _frame(letters.upper(), letters, field)


@lru_cache(maxsize=256)
def _frame(upper: str, given: str, field: str) -> Frame:
    unknown = [c for c in upper if c not in _LETTERS]
    if len(upper) != 3 or unknown:
        what = f"unknown letters {', '.join(map(repr, unknown))}" if unknown else f"{len(upper)} letters"
        raise ConventionError(f"{_EXPECTED}, got {given!r} ({what})", field=field)
    if set(upper) & _GEOGRAPHIC and set(upper) & _BODY:
        raise ConventionError(
            f"{_EXPECTED}, with N/E/S/W and F/B/L/R not mixed, got {given!r}: use NED or FRD, ENU or RFU", field=field
        )
    axes = [_LETTERS[c][0] for c in upper]
    for axis in range(3):
        repeated = [c for c, a in zip(given, axes, strict=True) if a == axis]
        if len(repeated) > 1:
            raise ConventionError(
                f"{_EXPECTED}, got {given!r}: {' and '.join(map(repr, repeated))} both name the "
                f"{_AXIS_NAMES[axis]} axis",
                field=field,
            )
    basis = np.zeros((3, 3))
    for row, c in enumerate(upper):
        axis, sign = _LETTERS[c]
        basis[row, axis] = sign
    basis.flags.writeable = False
    return Frame(upper, basis)


def change_of_basis(source: Frame, target: Frame) -> np.ndarray:
    """``C`` (3, 3) with ``p_target = C p_source`` for the coordinates of one physical point or direction."""
    c: np.ndarray = target.basis @ source.basis.T
    return c


def _signed_columns(source: Frame, target: Frame) -> tuple[np.ndarray, np.ndarray]:
    """C as (columns, signs): coordinate i in ``target`` is ``signs[i]`` times coordinate ``columns[i]``."""
    c = change_of_basis(source, target)
    columns = np.argmax(np.abs(c), axis=1)
    return columns, c[np.arange(3), columns]


def vectors_in_frame(vectors: np.ndarray, source: Frame, target: Frame) -> np.ndarray:
    """Points or directions (N, 3) given in ``source``, in ``target`` coordinates: ``p_B = C p_A``, exactly.

    C is a signed permutation, so each coordinate is one coordinate of the input, its sign flipped or not.
    """
    columns, signs = _signed_columns(source, target)
    return _gathered(vectors, columns, signs)


def quaternions_in_frame(q: np.ndarray, source: Frame, target: Frame) -> np.ndarray:
    """Hub quaternions (N, 4), (w, x, y, z), of rotations given in ``source``, as rotations in ``target``.

    ``R_B = C R_A C^T``, computed as ``q_B = (w, P v)`` with ``P = det(C) C`` the proper part of ``C``: the
    vector part is an axial vector. Exact: a signed permutation of the components.
    """
    columns, signs = _signed_columns(source, target)
    flip = source.handedness * target.handedness
    return _gathered(q, np.concatenate([[0], columns + 1]), np.concatenate([[1.0], signs * flip]))


def _gathered(rows: np.ndarray, columns: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """``rows[:, columns] * signs`` in one pass, a negated zero read as 0.0 (not -0.0)."""
    out: np.ndarray = np.take(rows, columns, axis=1)
    out *= signs
    out += 0.0
    return out


__all__ = [
    "FRAME_LETTERS",
    "Frame",
    "change_of_basis",
    "check_axes",
    "frame_of",
    "quaternions_in_frame",
    "vectors_in_frame",
]
