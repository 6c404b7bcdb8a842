"""Pydantic models of the v1 API: one rotation object per format, targets, requests and responses.

A rotation object is a discriminated union on ``format``. Each holds one
rotation or a batch: a value field holds the bare shape (a quaternion is 4
numbers) or a list of them (``[[w, x, y, z], ...]``). Conventions are fields,
never letter case or field names, and every response states them all, so a
rotation in a response is valid in a request. A target (``to``) is the same
object without its values.

Validation here is of shape, type and finiteness (strict numbers: no strings
or booleans, no NaN or infinity); the core checks the mathematics.

Validation fails fast, so that a bad body costs no more than a good one of
its size: every list stops at its first bad item (``FAIL_FAST``), and an object
with more than ``MAX_UNKNOWN_FIELDS`` unknown keys gets one error for them all.
"""

from __future__ import annotations

import operator
from enum import StrEnum
from functools import reduce
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, TypeAlias

import numpy as np
from annotated_types import Len
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    FailFast,
    Field,
    Tag,
    ValidationInfo,
    ValidatorFunctionWrapHandler,
    WithJsonSchema,
    WrapValidator,
    model_validator,
)
from pydantic_core import PydanticCustomError

import core
from core import FORMATS
from core.rigid import TRANSFORM_FORMATS

Finite = Annotated[float, Field(strict=True, allow_inf_nan=False)]


_VALUE_SETS: dict[str, type[StrEnum]] = {}


def value_set(kind: str, values: tuple[str, ...], description: str) -> type[StrEnum]:
    """One named enum per value set (``AngleUnit``, ``EulerSequence``...), a single OpenAPI component wherever used.

    The first use of a kind gives its description. Models store the plain strings (``use_enum_values``), so the
    core sees str.
    """
    known = _VALUE_SETS.get(kind)
    if known is not None:
        if tuple(member.value for member in known) != tuple(values):
            raise ValueError(f"Expected one value set per kind, got two for {kind!r}: {values} and {tuple(known)}")
        return known
    enum: type[StrEnum] = StrEnum(kind, {value: value for value in values})  # type: ignore[misc]
    enum.__doc__ = description
    enum.__module__ = __name__
    _VALUE_SETS[kind] = enum
    return enum


def _convention_enum(convention: core.Convention) -> type[StrEnum]:
    return value_set(convention.kind, convention.values, convention.description)


# The value-set enums, the value unions and the rotation unions below are built at run time from the format
# table, which a type checker cannot follow: under TYPE_CHECKING each is given its static meaning instead. An enum
# field holds its plain string (use_enum_values).
if TYPE_CHECKING:
    AngleUnit: TypeAlias = str
else:
    AngleUnit = value_set("AngleUnit", core.UNITS, "Unit of angles: radians or degrees.")
Unit = Annotated[AngleUnit, Field(description="Unit of every angle of this object.")]


class _FailFast(FailFast):
    """pydantic's ``FailFast``, hashable so that it may stand inside a ``Union``."""

    __hash__ = object.__hash__


#: Stop a list's validation at its first bad item.
FAIL_FAST = _FailFast()


def _depth(value: Any) -> int:
    if isinstance(value, np.ndarray):
        return value.ndim
    depth = 0
    while isinstance(value, list) and value:
        depth += 1
        value = value[0]
    return depth + (1 if isinstance(value, list) else 0)


#: Validation context key: validate long numeric batches with numpy (``service.pipeline`` sets it).
FAST_ARRAYS = "fast_arrays"
#: Batches at least this long are worth numpy's conversion.
FAST_ARRAY_MIN = 64


def numpy_batch(item_shape: tuple[int, ...]) -> WrapValidator:
    """Validate a long batch of numbers with numpy, in one C pass, when the context allows it.

    The batch becomes a float64 array of shape ``(N, *item_shape)`` when numpy
    reads it as ints or floats of that shape. Anything else (strings, nulls,
    ragged rows, wrong lengths) goes to pydantic's strict validation for a
    precise error. numpy would read ``true`` as 1, so the caller allows this
    only for a body in which no boolean stands in a list (``FAST_ARRAYS``).
    Non-finite numbers cannot arrive: JSON has none, and orjson refuses 1e400.
    """

    def validate(value: Any, handler: ValidatorFunctionWrapHandler, info: ValidationInfo) -> Any:
        if isinstance(value, list) and len(value) >= FAST_ARRAY_MIN and info.context and info.context.get(FAST_ARRAYS):
            try:
                array = np.array(value)
            except (ValueError, TypeError, OverflowError):  # ragged, or not numbers
                return handler(value)
            if array.dtype.kind in "iuf" and array.shape[1:] == item_shape:
                return array.astype(np.float64, copy=False)
        return handler(value)

    return WrapValidator(validate)


def binary_array(*item_shapes: tuple[int, ...], single: bool = True, what: str = "values") -> WrapValidator:
    """Take a numpy array (an ``.npy`` part of a multipart body, ``service.binary``) as it is, if it fits.

    JSON never yields an array, so any array here came in binary: it is
    float64 already, and passes when its shape is one value of one of
    ``item_shapes`` (if ``single``) or a non-empty batch of them, and every
    number is finite. Anything else goes to pydantic's validation.
    """

    def fits(shape: tuple[int, ...]) -> bool:
        for item in item_shapes:
            if (single and shape == item) or (len(shape) == len(item) + 1 and shape[1:] == item and shape[0] > 0):
                return True
        return False

    def validate(value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        if not isinstance(value, np.ndarray):
            return handler(value)
        shape = tuple(value.shape)
        if not fits(shape):
            shapes = [*(item_shapes if single else ()), *(("N", *item) for item in item_shapes)]
            raise PydanticCustomError(
                "array_shape",
                "Expected {what} of shape {expected} (N > 0), got an array of shape {shape}",
                {"what": what, "expected": " or ".join(map(_shape_text, shapes)), "shape": _shape_text(shape)},
            )
        finite = np.isfinite(value)
        if not finite.all():
            index = np.unravel_index(int(np.argmin(finite)), shape)
            raise PydanticCustomError(
                "finite_number",
                "Expected finite numbers, got {value} at index {index}",
                {"value": str(value[index]), "index": list(map(int, index))},
            )
        return float(value) if not shape else value

    return WrapValidator(validate)


def _shape_text(shape: tuple[Any, ...]) -> str:
    """A shape as Python writes it: (), (4,), (N, 3, 3)."""
    return f"({shape[0]},)" if len(shape) == 1 else f"({', '.join(map(str, shape))})"


def one_or_batch(
    single: Any,
    rank: int,
    description: str,
    item_shape: tuple[int, ...] = (),
    *,
    titles: tuple[str, str] = ("One value", "Batch"),
) -> Any:
    """A value of one rotation (nesting ``rank``, numpy shape ``item_shape``) or a non-empty batch of them.

    The branch is chosen by nesting depth, so an error names one shape only. ``titles`` name the two branches
    in the schema, for documentation and generated clients.
    """
    batch: Any = Annotated[list[single], Len(1, None), FAIL_FAST, numpy_batch(item_shape)]
    return Annotated[
        Annotated[single, Tag("single"), Field(title=titles[0])]
        | Annotated[batch, Tag("batch"), Field(title=titles[1])],
        Discriminator(lambda v: "batch" if _depth(v) > rank else "single"),
        binary_array(item_shape),
        Field(description=description),
    ]


# Fixed-length lists need no FAIL_FAST: pydantic checks their length before their items.


def vector(n: int) -> Any:
    return Annotated[list[Finite], Len(n, n)]


def square(n: int) -> Any:
    row: Any = vector(n)
    return Annotated[list[row], Len(n, n)]


def _vectors_tag(value: Any) -> str:
    """Pick the vector branch by nesting and length; anything else fails in the 3D branch."""
    if not isinstance(value, list):
        return "3d"
    if _depth(value) <= 1:
        return "2d" if len(value) == 2 else "3d"
    return "2d_batch" if len(value[0]) == 2 else "3d_batch"


def vector_count(value: Vectors) -> int:
    """How many vectors a ``Vectors`` value holds: 1 for a bare vector."""
    return len(value) if _depth(value) > 1 else 1


def vector_dimension(value: Any) -> int:
    """2 or 3 (or what was sent) for a ``Vectors`` value, one vector or a batch."""
    return len(value[0]) if _depth(value) > 1 else len(value)


if TYPE_CHECKING:
    # Batches of at least FAST_ARRAY_MIN numbers may arrive as float64 arrays (numpy_batch).
    AngleValue: TypeAlias = float | list[float] | np.ndarray
    Vectors: TypeAlias = list[float] | list[list[float]] | np.ndarray
    Numbers: TypeAlias = list[float] | np.ndarray
else:
    #: A non-empty list of numbers (weights, times).
    Numbers = Annotated[
        list[Finite], Len(1, None), FAIL_FAST, numpy_batch(()), binary_array((), single=False, what="numbers")
    ]
    AngleValue = one_or_batch(Finite, 0, "One angle, or a list of angles (a batch).", titles=("Angle", "Angle batch"))
    Vectors = Annotated[
        Annotated[vector(2), Tag("2d"), Field(title="2D vector")]
        | Annotated[vector(3), Tag("3d"), Field(title="3D vector")]
        | Annotated[
            Annotated[list[vector(2)], Len(1, None), FAIL_FAST, numpy_batch((2,))],
            Tag("2d_batch"),
            Field(title="2D vector batch"),
        ]
        | Annotated[
            Annotated[list[vector(3)], Len(1, None), FAIL_FAST, numpy_batch((3,))],
            Tag("3d_batch"),
            Field(title="3D vector batch"),
        ],
        Discriminator(_vectors_tag),
        binary_array((2,), (3,), what="vectors"),
        Field(description="[x, y] or [x, y, z], or a list of them (a batch)."),
    ]


#: Unknown keys of one object reported one by one; beyond this, one error names the first few.
MAX_UNKNOWN_FIELDS = 20


class _Model(BaseModel):
    # Reply schemas require every field the server always sends (OpenAPI gets separate input and output
    # schemas); enums are stored as their plain strings.
    model_config = ConfigDict(
        extra="forbid", allow_inf_nan=False, use_enum_values=True, json_schema_serialization_defaults_required=True
    )

    @model_validator(mode="before")
    @classmethod
    def _few_unknown_fields(cls, data: Any) -> Any:
        """One error for many unknown keys: ``extra="forbid"`` would build one per key (seconds for 300,000)."""
        if isinstance(data, dict) and len(data) > len(cls.model_fields) + MAX_UNKNOWN_FIELDS:
            unknown = [key for key in data if key not in cls.model_fields]
            if len(unknown) > MAX_UNKNOWN_FIELDS:
                shown = ", ".join(repr(key)[:40] for key in unknown[:5])
                raise PydanticCustomError(
                    "extra_forbidden",
                    "Expected only the fields {fields}, got {count} unknown fields ({shown}, ...)",
                    {"fields": ", ".join(cls.model_fields), "count": len(unknown), "shown": shown},
                )
        return data


# Rotations and targets, one of each per row of the format table (core.FORMATS). A target is a format and
# its conventions; a rotation model extends its target with the value fields and `normalize`.


class _Target(_Model):
    #: The row this model was made from.
    row: ClassVar[core.Format]
    if TYPE_CHECKING:
        # Each model made from a row declares it, as the Literal of the row's name.
        format: str

    @model_validator(mode="before")
    @classmethod
    def _expand_preset(cls, data: Any) -> Any:
        """Fill in the conventions a known ``preset`` gives (``core.PRESETS``) that were not sent.

        So a preset stands in for required conventions (an Euler ``sequence``), and the reply states what it
        expanded to. An unknown preset is left to the field's own validation.
        """
        if not isinstance(data, dict):
            return data
        preset = core.PRESETS.get(data["preset"]) if isinstance(data.get("preset"), str) else None
        if preset is None:
            return data
        filled = {k: v for k, v in preset.conventions.items() if k not in data and cls.row.convention(k) is not None}
        return {**data, **filled} if filled else data

    def conventions(self) -> dict[str, str]:
        """The conventions sent, without the values: the core fills in the preset's, then the defaults."""
        sent = self.model_fields_set
        return {
            c.name: getattr(self, c.name)
            for c in self.row.conventions
            if c.name in sent and getattr(self, c.name) is not None
        }

    def unwraps(self) -> bool:
        """Whether this target asks for a ``continuous`` output (formats with angles to unwrap)."""
        return bool(getattr(self, "continuous", False))

    def spec(self) -> core.Spec:
        """The resolved conventions, for the core (pydantic has checked every value)."""
        return core.spec(self.row.name, self.conventions())


_NORMALIZE = Field(
    False,
    exclude=True,
    description="Project values beyond the tolerance onto a rotation instead of refusing them (the measured defect "
    "comes back as a `normalized` warning). No effect for formats whose every value is a rotation.",
)


class _Rotation(_Model):
    normalize: Annotated[bool, Field(strict=True)] = _NORMALIZE
    row: ClassVar[core.Format]

    def values(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in self.row.fields}

    def is_batch(self) -> bool:
        first = self.row.fields[0]
        return _depth(getattr(self, first.name)) > first.rank

    def count(self) -> int:
        """Number of rotations held."""
        return len(getattr(self, self.row.fields[0].name)) if self.is_batch() else 1


def _item(shape: tuple[int, ...]) -> Any:
    """The type of one value of ``shape``: a number, a vector or a matrix of finite numbers."""
    if not shape:
        return Finite
    if len(shape) == 1:
        return vector(shape[0])
    return square(shape[0])


def _value_type(fmt: core.Format, field: core.ValueField) -> Any:
    name = fmt.title if len(fmt.fields) == 1 else f"{fmt.title} {field.name}"
    value = one_or_batch(_item(field.shape), field.rank, field.description, field.shape, titles=(name, f"{name} batch"))
    if field.rank == 2:
        # A oneOf of two nested lists (one matrix, or a batch) makes generated clients that fail mypy --strict
        # (openapi-python-client 0.29); the schema states the choice one level down instead. The server still
        # refuses a matrix of the wrong size and a mix of rows and matrices.
        n = field.shape[0]
        row = {"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n}
        value = Annotated[
            value,
            WithJsonSchema(
                {
                    "type": "array",
                    "minItems": 1,
                    "items": {
                        "oneOf": [
                            {**row, "title": f"{name} row"},
                            {
                                "type": "array",
                                "items": row,
                                "minItems": n,
                                "maxItems": n,
                                "title": f"{name} in a batch",
                            },
                        ]
                    },
                }
            ),
        ]
    return value


def _checked_by_core(convention: core.Convention) -> AfterValidator:
    """Check a value with the convention's own check (frames: ``FFU`` repeats an axis), as a validation error."""
    check = convention.check
    assert check is not None

    def validate(value: str) -> str:
        try:
            return check(value)
        except core.RotationError as error:
            raise PydanticCustomError("convention", "{message}", {"message": error.message}) from None

    return AfterValidator(validate)


def _convention_field(convention: core.Convention) -> tuple[Any, Any]:
    # An optional convention may be absent (its default None is never validated) but, like every convention,
    # is never null.
    if convention.check is not None:
        return Annotated[
            str, Field(strict=True), _checked_by_core(convention), Field(description=convention.description)
        ], None
    enum = _convention_enum(convention)
    if convention.optional:
        return Annotated[enum, Field(description=convention.description)], None
    # Any case is accepted; a value that is no sequence in any case is reported as sent.
    validators = (
        [BeforeValidator(lambda v: v.upper() if isinstance(v, str) and v.upper() in convention.values else v)]
        if convention.kind == "EulerSequence"
        else []
    )
    annotation = Annotated[enum, *validators, Field(description=convention.description)]  # type: ignore[valid-type]
    return annotation, (... if convention.default is None else convention.default)


_CONTINUOUS = Annotated[
    bool,
    Field(
        strict=True,
        description="On a batch output: unwrap the outer angles along the batch, so that consecutive rows never "
        "differ by more than 180 deg (animation curves). The same rotations, outside the output ranges; echoed "
        "when true. On an input it changes no value, but its angles beyond 2 pi draw no `angle_looks_like_degrees` "
        "warning: they are unwrapped on purpose.",
    ),
]


def _docstring(fmt: core.Format) -> str:
    ranges = "; ".join(f"{name} in {text}" for name, text in fmt.output_ranges.items())
    return f"{fmt.description}\n\nOutput: {ranges}."


def _model(
    name: str, bases: tuple[type, ...], fields: dict[str, tuple[Any, Any]], doc: str, row: core.Format, **config: Any
) -> type[BaseModel]:
    namespace: dict[str, Any] = {
        "__module__": __name__,
        "__qualname__": name,
        "__doc__": doc,
        "__annotations__": {k: t for k, (t, _) in fields.items()},
        "row": row,
        **{k: d for k, (_, d) in fields.items() if d is not ...},
    }
    if config:
        namespace["model_config"] = ConfigDict(**config)  # type: ignore[typeddict-item]
    return type(name, bases, namespace)


def _preset_may_give(document: dict[str, Any]) -> None:
    """In the request schemas of rotations and targets, the required conventions a preset can give (an Euler
    ``sequence`` and ``frame``) are not required: validation still asks for them once the preset is expanded
    (``_expand_preset``), and their descriptions say so. Replies always state them. Idempotent."""
    schemas = document.get("components", {}).get("schemas", {})
    for row in FORMATS.values():
        required = [c for c in row.conventions if c.default is None and not c.optional]
        for name in (f"{row.title}-Input", row.title, f"{row.title}Target"):
            schema = schemas.get(name)
            if not required or schema is None or "required" not in schema:
                continue
            schema["required"] = [field for field in schema["required"] if all(field != c.name for c in required)]
            for c in required:
                schema["properties"][c.name]["description"] = f"{c.description} Required unless `preset` gives it."


def example_rotation(fmt: core.Format) -> dict[str, Any]:
    """The row's example as a rotation object of a request."""
    return {"format": fmt.name, **fmt.example}


def _models_of(fmt: core.Format) -> tuple[type[BaseModel], type[BaseModel]]:
    """The target and rotation models of one format row."""
    conventions = {c.name: _convention_field(c) for c in fmt.conventions}
    options = {"continuous": (_CONTINUOUS, False)} if fmt.continuous else {}
    target = _model(
        f"{fmt.title}Target",
        (_Target,),
        {"format": (Literal[fmt.name], ...), **conventions, **options},
        f"The {fmt.name} format and its conventions, without values: a target.",
        fmt,
    )
    values = {f.name: (_value_type(fmt, f), ...) for f in fmt.fields}
    rotation = _model(
        fmt.title,
        (target, _Rotation),
        values,
        _docstring(fmt),
        fmt,
        json_schema_extra={"examples": [example_rotation(fmt)]},
    )
    return target, rotation


_MODELS = {name: _models_of(fmt) for name, fmt in FORMATS.items()}
#: The target model of each format, by format name.
TARGETS: dict[str, type[BaseModel]] = {name: pair[0] for name, pair in _MODELS.items()}
#: The rotation model of each format, by format name.
ROTATIONS: dict[str, type[BaseModel]] = {name: pair[1] for name, pair in _MODELS.items()}

if TYPE_CHECKING:

    class _AnyRotation(_Target, _Rotation):
        """What every rotation model is: a target of its format, with values."""

    Rotation: TypeAlias = _AnyRotation
    Target: TypeAlias = _Target
else:
    Rotation = Annotated[
        reduce(operator.or_, ROTATIONS.values()),
        Field(discriminator="format", title="Rotation"),
    ]
    Target = Annotated[
        reduce(operator.or_, TARGETS.values()),
        Field(discriminator="format", title="Target"),
    ]


# Requests


class ConvertRequest(_Model):
    rotation: Rotation
    to: Target = Field(description="Target format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rotation": {"format": "quaternion", "quaternion": [0.7071067811865476, 0, 0, 0.7071067811865476]},
                    "to": {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
                }
            ]
        }
    )


#: Most targets of one convert-many request.
MAX_TARGETS = 32


class ConvertManyRequest(_Model):
    rotation: Rotation
    to: Annotated[list[Target], Len(1, MAX_TARGETS), FAIL_FAST] = Field(
        description=f"1 to {MAX_TARGETS} target formats and conventions. The rotations times the targets are at most "
        "MAX_BATCH."
    )
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rotation": {"format": "quaternion", "quaternion": [0.7071067811865476, 0, 0, 0.7071067811865476]},
                    "to": [
                        {"format": "euler", "sequence": "ZYX", "frame": "intrinsic", "unit": "deg"},
                        {"format": "angle_2d", "unit": "deg"},
                    ],
                }
            ]
        }
    )


class ComposeRequest(_Model):
    rotations: Annotated[list[Rotation], Len(1, None), FAIL_FAST] = Field(
        description="Applied in list order: rotations[0] first. Each holds one rotation or a batch of one common N; "
        "single ones broadcast. All of one dimension."
    )
    to: Target | None = Field(None, description="Defaults to the first rotation's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rotations": [
                        {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"},
                        {"format": "axis_angle", "axis": [1, 0, 0], "angle": 90, "unit": "deg"},
                    ],
                    "to": {"format": "quaternion", "order": "wxyz"},
                }
            ]
        }
    )


class InverseRequest(_Model):
    rotation: Rotation
    to: Target | None = Field(None, description="Defaults to the rotation's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rotation": {
                        "format": "euler",
                        "angles": [30, 20, 10],
                        "sequence": "ZYX",
                        "frame": "intrinsic",
                        "unit": "deg",
                    },
                }
            ]
        }
    )


class ApplyRequest(_Model):
    rotation: Rotation
    vectors: Vectors
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"},
                    "vectors": [[1, 0, 0], [0, 1, 0]],
                }
            ]
        }
    )


class DistanceRequest(_Model):
    a: Rotation
    b: Rotation
    unit: Unit = "rad"
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "a": {"format": "quaternion", "quaternion": [1, 0, 0, 0]},
                    "b": {"format": "axis_angle", "axis": [0, 1, 0], "angle": 45, "unit": "deg"},
                    "unit": "deg",
                }
            ]
        }
    )


class FromVectorsRequest(_Model):
    source: Vectors = Field(description="Direction(s) to rotate from; non-zero.")
    target: Vectors = Field(description="Direction(s) to rotate onto; non-zero, same dimension as source.")
    to: Target | None = Field(None, description="Defaults to a wxyz quaternion (a 2D complex number for 2D vectors).")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "source": [1, 0, 0],
                    "target": [0, 1, 0],
                    "to": {"format": "axis_angle", "unit": "deg"},
                }
            ]
        }
    )


class MeanRequest(_Model):
    rotation: Rotation = Field(description="The rotations to average, usually a batch.")
    weights: Numbers | None = Field(None, description="One non-negative weight per rotation; equal weights by default.")
    to: Target | None = Field(None, description="Defaults to the rotation's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rotation": {
                        "format": "euler",
                        "angles": [[10, 0, 0], [20, 0, 0], [30, 5, 0]],
                        "sequence": "ZYX",
                        "frame": "intrinsic",
                        "unit": "deg",
                    },
                    "weights": [1, 1, 2],
                }
            ]
        }
    )


#: The largest seed the server draws: 2**53 - 1, exact in every JSON client (JavaScript reads numbers as doubles).
MAX_DRAWN_SEED = 2**53 - 1


class RandomRequest(_Model):
    count: Annotated[int, Field(strict=True, ge=1)] | None = Field(
        None,
        description="How many rotations, at most MAX_BATCH: a batch, even of 1. Absent or null: one rotation, not "
        "a batch.",
    )
    seed: Annotated[int, Field(strict=True, ge=0, le=core.MAX_SEED)] | None = Field(
        None,
        description="Seeds the generator: the same seed, count, dimension and `to` give the same reply. Absent or "
        f"null: the server draws one (at most {MAX_DRAWN_SEED}, exact as a JSON number anywhere) and returns it.",
    )
    dimension: Annotated[int, Field(strict=True, ge=2, le=3)] | None = Field(
        None, description="2 or 3. Absent or null: the dimension of `to`, or 3 without `to`."
    )
    to: Target | None = Field(
        None,
        description="Defaults to a wxyz quaternion (3D) or a complex number (2D). A 3D target with dimension 2 gives "
        "turns about z; a 2D target with dimension 3 is refused.",
    )
    model_config = ConfigDict(
        json_schema_extra={"examples": [{"count": 2, "seed": 42, "to": {"format": "axis_angle", "unit": "deg"}}]}
    )


class ChangeFrameRequest(_Model):
    rotation: Rotation = Field(
        description="Rotations in frame A: their `axes` (or `preset`) is required. 3D formats only."
    )
    vectors: Vectors | None = Field(None, description="Directions in frame A, [x, y, z] or a batch.")
    points: Vectors | None = Field(
        None, description="Points in frame A, [x, y, z] or a batch; the frames share their origin."
    )
    to: Target = Field(description="Frame B (its `axes` or `preset` is required), and the format of the reply.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rotation": {
                        "format": "quaternion",
                        "quaternion": [0, 0.7071067811865476, 0, 0.7071067811865476],
                        "preset": "unity",
                    },
                    "points": [[1, 2, 3]],
                    "vectors": [0, 0, 1],
                    "to": {"format": "quaternion", "preset": "ros"},
                }
            ]
        }
    )


# Responses

if TYPE_CHECKING:
    WarningCode: TypeAlias = str
else:
    WarningCode = value_set(
        "WarningCode",
        ("gimbal_lock", "normalized", "angle_looks_like_degrees", "more_warnings"),
        "gimbal_lock: an Euler output lost a degree of freedom and angles[2] was set to 0. normalized: the input was "
        "projected onto a rotation (the defect is in the message). angle_looks_like_degrees: a radian input above "
        "2 pi. more_warnings: the list was cut short.",
    )


class ReplyWarning(_Model):
    """Something the client should know about an answer that is nonetheless right."""

    code: WarningCode
    index: int | None = Field(description="The rotation's position in its batch, or null for a single rotation.")
    message: str


class RotationResponse(_Model):
    rotation: Rotation
    warnings: list[ReplyWarning]


class TargetError(_Model):
    """One offending input of a target's problem (as a problem's `errors`)."""

    loc: list[str | int]
    message: str


class TargetProblem(_Model):
    """Why one target of a convert-many request has no result: the problem a convert to it alone would send."""

    type: str
    title: str
    status: int
    detail: str
    errors: list[TargetError]


class TargetResult(_Model):
    """One target's result: its rotation and warnings, or its problem."""

    rotation: Rotation | None = Field(description="The rotations in this target, or null when it has a problem.")
    warnings: list[ReplyWarning] = Field(description="This target's own warnings, such as `gimbal_lock`.")
    problem: TargetProblem | None = Field(description="Why this target has no result, or null.")


class ConvertManyResponse(_Model):
    results: list[TargetResult] = Field(description="One per target, in the order of `to`.")
    warnings: list[ReplyWarning] = Field(
        description="The input's warnings (`normalized`, `angle_looks_like_degrees`), once for every target."
    )


class RandomResponse(_Model):
    rotation: Rotation
    warnings: list[ReplyWarning]
    seed: Annotated[int, Field(ge=0, le=core.MAX_SEED)] = Field(
        description="The seed used (the request's, or the one the server drew): send it back to repeat the reply."
    )


class ChangeFrameResponse(_Model):
    rotation: Rotation = Field(description="The same physical rotations, in frame B, in the `to` format.")
    vectors: Vectors | None = Field(description="The directions in frame B (null when none were sent).")
    points: Vectors | None = Field(description="The points in frame B (null when none were sent).")
    change_of_basis: list[list[float]] = Field(
        description="C (3x3, rows), with p_B = C p_A; det C = -1 when the handedness flips. Rotations map as "
        "R_B = C R_A C^T."
    )
    warnings: list[ReplyWarning]


class ApplyResponse(_Model):
    vectors: Vectors = Field(description="The rotated vectors, in the shape of the request's vectors (or batch).")
    warnings: list[ReplyWarning] = Field(
        description="The rotation's warnings (`normalized`, `angle_looks_like_degrees`)."
    )


class DistanceResponse(_Model):
    angle: AngleValue = Field(description="Geodesic angle in [0, pi] rad or [0, 180] deg; a list for batches.")
    unit: Unit
    warnings: list[ReplyWarning] = Field(
        description="The warnings of `a`, then of `b` (`normalized`, `angle_looks_like_degrees`), each naming its "
        "input."
    )


class ConventionInfo(_Model):
    values: list[str] = Field(description="The values; empty for `axes`, which takes any frame (see `frame_letters`).")
    default: str | None = Field(description="null when the convention is required, or optional.")
    optional: bool = Field(description="Whether it may be absent with no default (`axes`, `preset`, `signs`).")
    description: str


if TYPE_CHECKING:
    Handedness: TypeAlias = str
else:
    Handedness = value_set(
        "Handedness",
        ("right", "left"),
        "right: x cross y = z (FLU, NED, RDF). left: x cross y = -z (Unity's RUF, Unreal's FRU); there a positive "
        "angle turns by the left-hand rule.",
    )


class PresetInfo(_Model):
    """An ecosystem preset: its frame and the storage conventions it fills in."""

    name: str
    description: str
    conventions: dict[str, str] = Field(
        description="What the preset fills in, by convention name (`axes`, `order`, `sequence`, `frame`, `signs`, "
        "`unit`); a format takes those it has."
    )
    handedness: Handedness = Field(description="The handedness of the preset's frame.")
    sources: list[str] = Field(description="The documents and code the preset was checked against.")
    notes: str = Field(description="What the sources leave ambiguous, and the reading taken.")


class FormatInfo(_Model):
    name: str
    dimension: Annotated[int, Field(ge=2, le=3, description="2 or 3.")]
    description: str
    fields: dict[str, str] = Field(description="Value fields and their shapes.")
    value_shapes: dict[str, list[int]] = Field(
        description="Each value field's shape for one rotation: [] for a number, [4] for a quaternion, [3, 3] for "
        "a matrix. A batch adds a leading axis."
    )
    conventions: dict[str, ConventionInfo]
    output_ranges: dict[str, str]
    normalizable: bool = Field(description="Whether values can be off a rotation (and so be refused or normalized).")


class Limits(_Model):
    """This server's limits, for clients that split big batches."""

    max_batch: int = Field(description="Largest length of any batch dimension of a request (MAX_BATCH).")
    max_body_bytes: int = Field(description="Largest JSON request body, in bytes (MAX_BODY_BYTES).")
    max_binary_body_bytes: int = Field(description="Largest multipart (binary) request body, in bytes.")
    tolerance: float = Field(description="Tolerance of the unit-norm and orthogonality checks (TOLERANCE).")


class FormatsResponse(_Model):
    formats: list[FormatInfo]
    presets: list[PresetInfo]
    frame_letters: dict[str, str] = Field(
        description="The letters of a frame (`axes`), each the direction of +x, +y or +z; N/E/S/W are aliases of "
        "F/R/B/L (a vehicle at zero yaw faces north)."
    )
    interpolation_methods: list[str]
    limits: Limits
    kernels: str = Field(
        description="The core's kernels in this server: `c` (the fused C ones), or `numpy` (the reference, where "
        "the install had no C compiler or ROTATION_KERNELS=numpy)."
    )
    kernel_threads: int = Field(
        description="Threads the C kernels cut a large batch across (ROTATION_KERNEL_THREADS, else the CPUs the "
        "server may use, at most 4); a batch too small to gain from threads runs in one.",
        examples=[2],
    )


# Interpolation

if TYPE_CHECKING:
    InterpolationMethod: TypeAlias = str
    InterpolationPath: TypeAlias = str
else:
    InterpolationMethod = value_set(
        "InterpolationMethod",
        core.INTERPOLATION_METHODS,
        "slerp: piecewise geodesic at constant speed. nlerp: normalized linear, piecewise. nlerp_blow: nlerp with "
        "Blow's correction of t, nearly constant speed. lerp: component-wise in the keyframes' own format, then "
        "projected (as the source talk shows the pitfalls). squad: Shoemake's spherical quadrangle, C1 even for uneven "
        "times. spline: C2 cubic rotation spline (scipy's RotationSpline in 3D). bezier: De Casteljau with slerp, "
        "keyframes as control points.",
    )
    InterpolationPath = value_set(
        "InterpolationPath",
        core.PATHS,
        "shortest: flip each quaternion (or spinor) into the hemisphere of the one before. direct: use the signs as "
        "given.",
    )


class Keyframe(_Model):
    time: Finite = Field(description="Keyframe time; strictly increasing along the list.")
    rotation: Rotation = Field(description="One rotation (not a batch).")


def check_keyframes_and_samples(keyframes: object, start: object, end: object, samples: object, times: object) -> None:
    """An interpolation request's shape, for rotations and transforms alike: ``keyframes`` or both ``start`` and
    ``end``, and exactly one of ``samples`` and ``times``."""
    has_start, has_end = start is not None, end is not None
    if keyframes is not None and (has_start or has_end):
        raise ValueError("Expected either `keyframes` or both `start` and `end`, got both")
    if keyframes is None and not (has_start and has_end):
        got = "`start` without `end`" if has_start else "`end` without `start`" if has_end else "neither"
        raise ValueError(f"Expected either `keyframes` or both `start` and `end`, got {got}")
    if (samples is None) == (times is None):
        raise ValueError(
            "Expected exactly one of `samples` and `times`, got " + ("both" if samples is not None else "neither")
        )


class InterpolateRequest(_Model):
    keyframes: Annotated[list[Keyframe], Len(2, None), FAIL_FAST] | None = Field(
        None, description="At least two keyframes with strictly increasing times. Or give `start` and `end`."
    )
    start: Rotation | None = Field(None, description="With `end`, instead of keyframes: times 0 and 1.")
    end: Rotation | None = None
    method: InterpolationMethod = Field("slerp", description="The interpolation method (see each value).")
    samples: Annotated[int, Field(strict=True, ge=2)] | None = Field(
        None, description="Number of evenly spaced times over [first, last] time, endpoints included."
    )
    times: Numbers | None = Field(None, description="Explicit sample times, each within [first, last] keyframe time.")
    path: InterpolationPath = Field("shortest", description="Quaternion and spinor sign handling.")
    to: Target | None = Field(None, description="Defaults to the first keyframe's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "keyframes": [
                        {
                            "time": 0,
                            "rotation": {
                                "format": "euler",
                                "angles": [0, 90, 0],
                                "sequence": "ZYX",
                                "frame": "intrinsic",
                                "unit": "deg",
                            },
                        },
                        {
                            "time": 1,
                            "rotation": {
                                "format": "euler",
                                "angles": [90, 45, 90],
                                "sequence": "ZYX",
                                "frame": "intrinsic",
                                "unit": "deg",
                            },
                        },
                    ],
                    "method": "slerp",
                    "samples": 5,
                }
            ]
        }
    )

    @model_validator(mode="after")
    def _one_of_each(self) -> InterpolateRequest:
        check_keyframes_and_samples(self.keyframes, self.start, self.end, self.samples, self.times)
        return self


class InterpolateResponse(_Model):
    times: list[float] = Field(description="The sample times.")
    rotations: Rotation = Field(description="One rotation per sample time, as a batch.")
    method: InterpolationMethod
    path: InterpolationPath
    warnings: list[ReplyWarning]


#: Fields a reply's rotation carries only when they apply: optional conventions (``axes``, ``preset``) and
#: ``continuous``, which is echoed when true.
OPTIONAL_IN_REPLIES = frozenset(
    {c.name for f in FORMATS.values() for c in f.conventions if c.optional} | {"continuous"}
)


def title_split_schemas(document: dict[str, Any]) -> None:
    """Title each request and reply schema of a model by its component name (``QuaternionInput``,
    ``QuaternionOutput``): generators name classes by title, and two schemas titled ``Quaternion`` would be one.

    A reply schema requires every field the server always sends, so the fields of ``OPTIONAL_IN_REPLIES`` are
    dropped from its ``required``."""
    _preset_may_give(document)
    for name, schema in document.get("components", {}).get("schemas", {}).items():
        if name.endswith(("-Input", "-Output")):
            schema["title"] = name.replace("-", "")
        if name.endswith("-Output") and "required" in schema:
            schema["required"] = [field for field in schema["required"] if field not in OPTIONAL_IN_REPLIES]


_UNION_TAGS = frozenset({"single", "batch", "2d", "3d", "2d_batch", "3d_batch"})
#: The format names that tag a union: the rotation formats' and the rigid transforms'.
_TAGGED = frozenset(FORMATS) | frozenset(TRANSFORM_FORMATS)


def public_loc(loc: Any) -> list[str | int]:
    """Drop pydantic's union tags from an error location.

    A rotation union adds its format as a tag (``["rotation", "euler", "sequence"]``)
    and the value types add ``single``/``batch``; neither is a field a client sent.
    A format name straight after the same name is the value field (``quaternion``)
    and stays.
    """
    out: list[str | int] = []
    previous: Any = None
    for part in loc:
        tag = part in _UNION_TAGS or (part in _TAGGED and previous not in _TAGGED)
        previous = part
        if not tag:
            out.append(part)
    return out
