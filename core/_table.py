"""The shape of the format table: what one row says about a format, as data.

A format is one :class:`Format` row (``core._codec.FORMATS``): its value
fields and their shapes, its conventions with their values and defaults, its
output ranges, its defect, its lerp rule, and its decoder and encoder. The
service builds its models, its catalogue and its warnings from the rows, so a
new format is one core module and one row.

Conventions are resolved once, into a :class:`Spec`, which the decoders and
encoders trust.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, overload

import numpy as np


@dataclass(frozen=True)
class Convention:
    """One convention of a format.

    ``kind`` names the value set, shared by every format that has it (the
    service makes one enum of each kind). ``default`` is None when the
    convention is required, unless it is ``optional`` (then it may be absent,
    and is absent from the resolved spec). ``check``, when given, takes the
    place of ``values``: it returns the canonical value or raises a
    ``ConventionError`` naming what is wrong (frames: ``FFU`` repeats an axis).
    """

    name: str
    kind: str
    values: tuple[str, ...]
    default: str | None
    description: str
    optional: bool = False
    check: Callable[[Any], str] | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class ValueField:
    """One value field of a format: the shape of one rotation's value, batches add a leading axis.

    ``angular`` fields are in the format's ``unit``; ``wraps`` marks an angle,
    which lerp steps by its wrapped difference.
    """

    name: str
    shape: tuple[int, ...]
    description: str
    angular: bool = False
    wraps: bool = False
    #: Components (of the flattened value) that a ``continuous`` output unwraps along the batch.
    unwrap: tuple[int, ...] = ()

    @property
    def rank(self) -> int:
        """Nesting depth of one value: 0 for a number, 1 for a vector, 2 for a matrix."""
        return len(self.shape)

    @property
    def width(self) -> int:
        """Numbers in one value."""
        return int(np.prod(self.shape, dtype=int))


@dataclass(frozen=True)
class LerpRule:
    """How ``lerp`` treats a format's own values, component by component.

    The keyframes' values become raw rows (K, width) by ``before`` (angles in
    radians, matrices for column vectors, quaternions (w, x, y, z)); the raw
    rows are lerped, angle columns (fields that ``wrap``) by their wrapped
    difference; ``project`` takes the lerped rows (M, width) and the sample
    times to rotations; the result is decoded in the ``raw`` conventions.

    ``hub`` names the dimension when the raw rows are the hub itself, lerped
    exactly as ``nlerp``; ``double_cover`` says v and -v are one rotation, so
    ``path`` applies.
    """

    before: Callable[[Mapping[str, np.ndarray], Spec], np.ndarray] | None = None
    project: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    raw: Mapping[str, str] = field(default_factory=dict)
    hub: int | None = None
    double_cover: bool = False


#: What a decoder returns: (hub, single, defect or None, radians that look like degrees or None).
Decoding = tuple[np.ndarray, bool, np.ndarray | None, np.ndarray | None]
#: What an encoder returns: (values, gimbal-locked flags or None).
Encoding = tuple[dict[str, np.ndarray], np.ndarray | None]
#: A decoder: (values, spec, tolerance, normalize) -> Decoding.
Decoder = Callable[[Mapping[str, Any], "Spec", float, bool], Decoding]
#: An encoder: (hub, spec) -> Encoding.
Encoder = Callable[[np.ndarray, "Spec"], Encoding]


class Row(Protocol):
    """What resolving conventions reads of a row: of this table (:class:`Format`) or of ``core.rigid``'s."""

    @property
    def name(self) -> str: ...
    @property
    def conventions(self) -> tuple[Convention, ...]: ...
    def convention(self, name: str) -> Convention | None: ...


@dataclass(frozen=True)
class Format:
    """A row of the format table.

    ``title`` names the format's models (``Quaternion``, ``AxisAngle``);
    ``defect`` says what the decoder measures when values may be off a
    rotation (None: every value is one); ``example`` is one rotation, values
    and conventions, for the docs.
    """

    name: str
    title: str
    dimension: int
    description: str
    fields: tuple[ValueField, ...]
    conventions: tuple[Convention, ...]
    output_ranges: Mapping[str, str]
    defect: str | None
    lerp: LerpRule
    example: Mapping[str, Any]
    decode: Decoder = field(repr=False)
    encode: Encoder = field(repr=False)

    @property
    def normalizable(self) -> bool:
        """Whether values can be off a rotation, and so be refused, or projected with ``normalize``."""
        return self.defect is not None

    @property
    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    def convention(self, name: str) -> Convention | None:
        return next((c for c in self.conventions if c.name == name), None)

    @property
    def continuous(self) -> bool:
        """Whether an output may be ``continuous``: some field has angles to unwrap along a batch."""
        return any(f.unwrap for f in self.fields)


class Spec:
    """A format with every convention resolved and checked (defaults filled in); the core trusts it.

    Make one with :func:`core.spec`; ``spec["unit"]`` reads a convention,
    ``spec.conventions`` holds them all in the row's order. Equal specs hash
    alike, so they group keyframes and key caches.
    """

    __slots__ = ("format", "conventions", "_key")

    def __init__(self, fmt: Format, conventions: Mapping[str, str]) -> None:
        self.format = fmt
        self.conventions = dict(conventions)
        self._key = (fmt.name, tuple(self.conventions.items()))

    def __getitem__(self, name: str) -> str:
        return self.conventions[name]

    @overload
    def get(self, name: str) -> str | None: ...
    @overload
    def get(self, name: str, default: str) -> str: ...
    def get(self, name: str, default: str | None = None) -> str | None:
        return self.conventions.get(name, default)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Spec) and other._key == self._key

    def __hash__(self) -> int:
        return hash(self._key)

    def __repr__(self) -> str:
        return f"Spec({self.format.name!r}, {self.conventions!r})"


@dataclass(frozen=True)
class Decoded:
    """Rotations decoded to the hub.

    Attributes
    ----------
    hub : ndarray, shape (N, 4) or (N, 2)
        Unit quaternions (w, x, y, z) in 3D, unit complex numbers in 2D.
    dimension : int
    single : bool
        The input held one rotation rather than a batch.
    defect : ndarray of shape (N,) or None
        Measured defect (norm or orthogonality) for formats that have one.
    radians_look_like_degrees : ndarray of bool, shape (N,), or None
        Radian angles above 2 pi in magnitude, probably degrees.
    """

    hub: np.ndarray
    dimension: int
    single: bool
    defect: np.ndarray | None = None
    radians_look_like_degrees: np.ndarray | None = None


@dataclass(frozen=True)
class Encoded:
    """Rotations in a target format, with every convention stated.

    ``values`` maps each value field to an array (batch axis first unless the
    input was single); ``conventions`` holds every convention of the format,
    defaults filled in (and the optional ones that were given: ``axes``,
    ``preset``); ``gimbal_locked`` flags Euler rotations whose third angle was
    set to zero; ``continuous`` says the angles were unwrapped along the batch.
    """

    format: str
    values: dict[str, np.ndarray]
    conventions: dict[str, str]
    gimbal_locked: np.ndarray | None = None
    continuous: bool = False
