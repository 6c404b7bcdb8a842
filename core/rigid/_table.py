"""The shape of the transform table: what one row says about a rigid-transform format, as data.

The rows mirror those of the rotation table (``core._table.Format``): value fields, conventions, output
ranges, defect, example, decoder and encoder; they live in a table of their own (``TRANSFORM_FORMATS``) so
that a transform is never mistaken for a rotation. A row whose ``rotation`` flag is set (``pose``,
``pose_2d``) also holds one rotation object of its dimension, in any rotation format of ``core.FORMATS``,
and its :class:`TransformSpec` carries that rotation's resolved :class:`core.Spec`.

Frames: a pose states its frame through its rotation (``axes``, ``preset``), its translation in the same
frame; the other 3D formats have ``axes`` and ``preset`` conventions of their own, resolved as a rotation's
(``core._codec.resolve_conventions``: a preset fills in the conventions the format has). 2D has no frame.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._table import Convention, Decoding, Encoded, Spec, ValueField

#: A decoder: (values, spec, tolerance, normalize) -> (hub, single, defect or None, degrees hint or None).
TransformDecoder = Callable[[Mapping[str, Any], "TransformSpec", float, bool], Decoding]
#: An encoder: (hub, spec) -> (values, the nested rotation's encoding or None).
TransformEncoder = Callable[[np.ndarray, "TransformSpec"], tuple[dict[str, np.ndarray], Encoded | None]]


@dataclass(frozen=True)
class TransformFormat:
    """A row of the transform table.

    ``fields`` are the transform's own value fields (a pose's ``translation``; a matrix); ``rotation`` says the
    format also holds a rotation object (any rotation format of its dimension) under the key ``rotation``.
    ``defect`` says what the decoder measures when values may be off a rigid transform.
    """

    name: str
    title: str
    dimension: int
    description: str
    fields: tuple[ValueField, ...]
    conventions: tuple[Convention, ...]
    output_ranges: Mapping[str, str]
    defect: str | None
    example: Mapping[str, Any]
    decode: TransformDecoder = field(repr=False)
    encode: TransformEncoder = field(repr=False)
    rotation: bool = False

    @property
    def normalizable(self) -> bool:
        return self.defect is not None

    @property
    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    def convention(self, name: str) -> Convention | None:
        return next((c for c in self.conventions if c.name == name), None)

    @property
    def framed(self) -> bool:
        """Whether the format states a coordinate frame: through ``axes`` of its own, or its rotation's (3D)."""
        return self.dimension == 3 and (self.rotation or self.convention("axes") is not None)


class TransformSpec:
    """A transform format with every convention resolved (and, for a pose, its rotation's :class:`core.Spec`)."""

    __slots__ = ("format", "conventions", "rotation", "_key")

    def __init__(self, fmt: TransformFormat, conventions: Mapping[str, str], rotation: Spec | None) -> None:
        self.format = fmt
        self.conventions = dict(conventions)
        self.rotation = rotation
        self._key = (fmt.name, tuple(self.conventions.items()), rotation)

    def __getitem__(self, name: str) -> str:
        return self.conventions[name]

    @property
    def axes(self) -> str | None:
        """The frame the transforms are in: the format's ``axes``, or a pose's rotation's; None when unstated."""
        if self.rotation is not None:
            return self.rotation.get("axes")
        return self.conventions.get("axes")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TransformSpec) and other._key == self._key

    def __hash__(self) -> int:
        return hash(self._key)

    def __repr__(self) -> str:
        return f"TransformSpec({self.format.name!r}, {self.conventions!r}, rotation={self.rotation!r})"


@dataclass(frozen=True)
class EncodedTransforms:
    """Transforms in a target format, every convention stated.

    ``values`` maps each value field to an array (batch axis first unless single); ``rotation`` is the
    nested rotation of a pose, itself encoded with all its conventions.
    """

    format: str
    values: dict[str, np.ndarray]
    conventions: dict[str, str]
    rotation: Encoded | None = None
