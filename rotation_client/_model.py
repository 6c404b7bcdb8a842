"""What the client sends and gets back: targets, rotations, results and the catalogue, all immutable.

Arrays are float64 numpy arrays. A batch has a leading axis: a batch of N quaternions has shape (N, 4), one
quaternion shape (4,). Conventions (``order``, ``unit``, ``sequence``, ``frame``, ``convention``) are plain strings,
sent exactly as given; the server fills in defaults and every reply states every convention.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

FloatArray: TypeAlias = npt.NDArray[np.float64]

#: Each format's value fields and their shapes for one rotation, as ``GET /v1/formats`` states them
#: (``value_shapes``). This is the catalogue of the service's v1 API, so that ``Rotations.of`` can name a bare array's
#: field and tell a batch from one rotation without a server; every catalogue a client fetches updates it (a format
#: the server adds becomes known), and a test compares it with a live server's catalogue.
VALUE_SHAPES: dict[str, dict[str, tuple[int, ...]]] = {
    "angle_2d": {"angle": ()},
    "complex_2d": {"complex": (2,)},
    "spinor_2d": {"spinor": (2,)},
    "matrix_2d": {"matrix": (2, 2)},
    "quaternion": {"quaternion": (4,)},
    "matrix": {"matrix": (3, 3)},
    "euler": {"angles": (3,)},
    "axis_angle": {"axis": (3,), "angle": ()},
    "rotation_vector": {"rotation_vector": (3,)},
    "mrp": {"mrp": (3,)},
}


def as_float64(values: npt.ArrayLike) -> FloatArray:
    """``values`` as a float64 array (no copy when it already is one)."""
    return np.asarray(values, dtype=np.float64)


def _shapes_of(name: str) -> dict[str, tuple[int, ...]]:
    shapes = VALUE_SHAPES.get(name)
    if shapes is None:
        known = ", ".join(repr(name) for name in VALUE_SHAPES)
        raise ValueError(
            f"Expected a known format ({known}), got {name!r}: call the client's formats() to learn the server's"
        )
    return shapes


@dataclass(frozen=True, init=False)
class Target:
    """A format and its conventions, without values: where a conversion goes (the ``to`` of a request).

    ``Target("euler", sequence="ZYX", frame="intrinsic", unit="deg")``. Conventions not given take the server's
    defaults (``order="wxyz"``, ``unit="rad"``, ``convention="column_vectors"``); Euler's ``sequence`` and
    ``frame`` have none.
    """

    format: str
    conventions: Mapping[str, str]

    def __init__(self, format: str, **conventions: str) -> None:  # noqa: A002 (the field's name)
        object.__setattr__(self, "format", format)
        object.__setattr__(self, "conventions", MappingProxyType(dict(conventions)))


@dataclass(frozen=True, eq=False)
class Rotations:
    """One rotation or a batch, in one format: its value fields, conventions and whether to normalize.

    ``values`` maps each value field of the format (``quaternion``; ``axis`` and ``angle`` for axis-angle) to a
    float64 array, with a leading batch axis for a batch. ``normalize=True`` asks the server to project values
    beyond its tolerance onto a rotation (with a ``normalized`` warning) instead of refusing them.
    """

    format: str
    values: Mapping[str, FloatArray]
    conventions: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    normalize: bool = False

    @classmethod
    def of(
        cls,
        name: str,
        values: npt.ArrayLike | Mapping[str, npt.ArrayLike],
        /,
        *,
        normalize: bool = False,
        **conventions: str,
    ) -> Rotations:
        """Rotations from arrays or lists: ``Rotations.of("quaternion", q, order="xyzw")``, or for several value
        fields a mapping, ``Rotations.of("axis_angle", {"axis": a, "angle": t}, unit="deg")``.

        A single array is the format's one value field (its name comes from the catalogue's ``value_shapes``).
        """
        if isinstance(values, Mapping):
            arrays = {name: as_float64(value) for name, value in values.items()}
        else:
            names = list(_shapes_of(name))
            if len(names) != 1:
                raise ValueError(f"Expected a mapping of the fields {names} of {name!r}, got one array")
            arrays = {names[0]: as_float64(values)}
        return cls(name, MappingProxyType(arrays), MappingProxyType(dict(conventions)), normalize)

    @property
    def array(self) -> FloatArray:
        """The one value field's array; a ValueError naming the fields when the format has several."""
        if len(self.values) != 1:
            raise ValueError(f"Expected one value field, got {list(self.values)}: read `values` by name")
        return next(iter(self.values.values()))

    @property
    def single(self) -> bool:
        """True when the values have no batch axis (one rotation)."""
        name, array = next(iter(self.values.items()))
        return array.ndim == len(_shapes_of(self.format)[name])

    def __len__(self) -> int:
        """Rotations held: 1 for a single rotation."""
        return 1 if self.single else len(next(iter(self.values.values())))


@dataclass(frozen=True)
class ReplyWarning:
    """Something to know about a right answer: ``code`` (``normalized``, ``gimbal_lock``,
    ``angle_looks_like_degrees``, ``more_warnings``), the rotation's ``index`` in its batch (None for a single
    rotation) and a message."""

    code: str
    index: int | None
    message: str


@dataclass(frozen=True)
class RotationResult:
    """A reply holding rotations (convert, compose, inverse, from_vectors, mean) and its warnings."""

    rotation: Rotations
    warnings: tuple[ReplyWarning, ...]


@dataclass(frozen=True)
class RandomResult(RotationResult):
    """Random rotations and the seed that repeats them."""

    seed: int


@dataclass(frozen=True, eq=False)
class VectorsResult:
    """Rotated vectors, shaped as the request's vectors (N, 3) or (3,) (2 for 2D), and the rotation's warnings."""

    vectors: FloatArray
    warnings: tuple[ReplyWarning, ...] = ()


@dataclass(frozen=True, eq=False)
class DistanceResult:
    """Geodesic angles in [0, pi] rad or [0, 180] deg: a float for two single rotations, else an (N,) array; and
    the warnings of ``a``, then of ``b``."""

    angle: FloatArray | float
    unit: str
    warnings: tuple[ReplyWarning, ...] = ()


@dataclass(frozen=True, eq=False)
class InterpolationResult:
    """Samples of an interpolation: their times (S,), the rotations (a batch of S), the method and path used."""

    times: FloatArray
    rotations: Rotations
    method: str
    path: str
    warnings: tuple[ReplyWarning, ...]


@dataclass(frozen=True)
class Limits:
    """The server's limits: the largest batch, JSON and binary (multipart) body sizes in bytes, and its tolerance."""

    max_batch: int
    max_body_bytes: int
    max_binary_body_bytes: int
    tolerance: float


@dataclass(frozen=True)
class ConventionInfo:
    """A convention's values and default (None when required, as Euler's sequence and frame, or ``optional``:
    ``axes``, ``preset`` and ``signs`` may be absent). ``values`` is empty for ``axes``, which takes any frame's
    three letters (the server checks them)."""

    values: tuple[str, ...]
    default: str | None
    description: str
    optional: bool = False


@dataclass(frozen=True)
class FormatInfo:
    """One format of the catalogue: its value fields (descriptions and one rotation's shape), conventions and
    output ranges, and whether its values can be off a rotation (``normalizable``)."""

    name: str
    dimension: int
    description: str
    fields: Mapping[str, str]
    value_shapes: Mapping[str, tuple[int, ...]]
    conventions: Mapping[str, ConventionInfo]
    output_ranges: Mapping[str, str]
    normalizable: bool


@dataclass(frozen=True)
class Catalogue:
    """``GET /v1/formats``: every format by name, the interpolation methods and the server's limits."""

    formats: Mapping[str, FormatInfo]
    interpolation_methods: tuple[str, ...]
    limits: Limits
    #: The server's rotation kernels: "c" (fused) or "numpy" (the reference); "unknown" from an older server.
    kernels: str = "unknown"
