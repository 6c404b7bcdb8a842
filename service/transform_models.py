"""Pydantic models of the rigid-transform API (``/v1/transforms/...``), built from the transform table's rows.

A transform object is a discriminated union on ``format`` over ``core.rigid.TRANSFORM_FORMATS``, made as
the rotation objects are (``service.models``): each row gives a target model (the format and its
conventions) and a transform model (the target with its values). A pose's ``rotation`` is a rotation
object of ``service.models`` (any rotation format of the pose's dimension), so whatever accepts rotations
accepts a pose's rotation. Validation here is of shape, type and finiteness; the core checks the math.
"""

from __future__ import annotations

import operator
from functools import reduce
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal, TypeAlias, cast

import numpy as np
from annotated_types import Len
from pydantic import BaseModel, ConfigDict, Field, ValidatorFunctionWrapHandler, WrapValidator, model_validator
from pydantic_core import PydanticCustomError

import core
from core import rigid
from service.models import (
    FAIL_FAST,
    ROTATIONS,
    TARGETS,
    AngleValue,
    Finite,
    InterpolationPath,
    Numbers,
    Unit,
    Vectors,
    _convention_field,
    _depth,
    _Model,
    _value_type,
    check_keyframes_and_samples,
    value_set,
)

if TYPE_CHECKING:
    from service.models import Rotation


def _union(models: list[type[BaseModel]], title: str) -> Any:
    return Annotated[reduce(operator.or_, models), Field(discriminator="format", title=title)]


def _of_dimension(table: dict[str, type[BaseModel]], dimension: int) -> list[type[BaseModel]]:
    return [model for name, model in table.items() if core.FORMATS[name].dimension == dimension]


#: A pose's rotation, and a pose target's: any rotation (target) model of the pose's dimension.
_ROTATION_OF = {d: _union(_of_dimension(ROTATIONS, d), f"Rotation{d}D") for d in core.DIMENSIONS}
_ROTATION_TARGET_OF = {d: _union(_of_dimension(TARGETS, d), f"Target{d}D") for d in core.DIMENSIONS}


class _TransformTarget(_Model):
    #: The row this model was made from.
    row: ClassVar[rigid.TransformFormat]
    if TYPE_CHECKING:
        format: str

    def conventions(self) -> dict[str, str]:
        """The conventions sent: the core fills in the preset's, then the defaults (``rigid.transform_spec``)."""
        sent = self.model_fields_set
        return {
            c.name: getattr(self, c.name)
            for c in self.row.conventions
            if c.name in sent and getattr(self, c.name) is not None
        }

    def spec(self) -> rigid.TransformSpec:
        """The resolved format, conventions and (for a pose) rotation spec, for the core."""
        rotation = getattr(self, "rotation", None) if self.row.rotation else None
        return rigid.transform_spec(self.row.name, self.conventions(), rotation=rotation and rotation.spec())


class _Transform(_Model):
    normalize: Annotated[bool, Field(strict=True)] = Field(
        False,
        exclude=True,
        description="Project values beyond the tolerance onto a rigid transform instead of refusing them (the "
        "measured defect comes back as a `normalized` warning). A pose's rotation may ask for it too.",
    )
    row: ClassVar[rigid.TransformFormat]
    if TYPE_CHECKING:
        rotation: Rotation

    def values(self) -> dict[str, Any]:
        values = {f.name: getattr(self, f.name) for f in self.row.fields}
        if self.row.rotation:
            values["rotation"] = self.rotation.values()
        return values

    def normalizes(self) -> bool:
        return self.normalize or (self.row.rotation and self.rotation.normalize)

    def is_batch(self) -> bool:
        first = self.row.fields[0]
        return _depth(getattr(self, first.name)) > first.rank

    def count(self) -> int:
        """Number of transforms held (a pose's rotation holds as many, or is refused)."""
        return len(getattr(self, self.row.fields[0].name)) if self.is_batch() else 1


def _model(name: str, bases: tuple[type, ...], fields: dict[str, tuple[Any, Any]], doc: str, **extra: Any) -> Any:
    namespace: dict[str, Any] = {
        "__module__": __name__,
        "__qualname__": name,
        "__doc__": doc,
        "__annotations__": {k: t for k, (t, _) in fields.items()},
        **{k: d for k, (_, d) in fields.items() if d is not ...},
        **extra,
    }
    return type(name, bases, namespace)


def example_transform(row: rigid.TransformFormat) -> dict[str, Any]:
    return {"format": row.name, **row.example}


def _models_of(row: rigid.TransformFormat) -> tuple[type[BaseModel], type[BaseModel]]:
    conventions = {c.name: _convention_field(c) for c in row.conventions}
    rotation_target: dict[str, tuple[Any, Any]] = {}
    rotation: dict[str, tuple[Any, Any]] = {}
    if row.rotation:
        hub = "a wxyz quaternion" if row.dimension == 3 else "a complex number"
        rotation_target["rotation"] = (
            _ROTATION_TARGET_OF[row.dimension] | None,
            Field(None, description=f"The rotation's format and conventions; {hub} by default."),
        )
        rotation["rotation"] = (
            _ROTATION_OF[row.dimension],
            Field(description=f"Any {row.dimension}D rotation object: one rotation, or a batch of N."),
        )
    target = _model(
        f"{row.title}Target",
        (_TransformTarget,),
        {"format": (Literal[row.name], ...), **conventions, **rotation_target},
        f"The {row.name} transform format and its conventions, without values: a target.",
        row=row,
    )
    # _value_type reads only a row's title and fields, which both tables' rows have
    values = {f.name: (_value_type(cast(core.Format, row), f), ...) for f in row.fields}
    ranges = "; ".join(f"{name} in {text}" for name, text in row.output_ranges.items())
    transform = _model(
        row.title,
        (target, _Transform),
        {**rotation, **values},
        f"{row.description}\n\nOutput: {ranges}.",
        row=row,
        model_config=ConfigDict(json_schema_extra={"examples": [example_transform(row)]}),
    )
    return target, transform


_MODELS = {name: _models_of(row) for name, row in rigid.TRANSFORM_FORMATS.items()}
TRANSFORM_TARGETS: dict[str, type[BaseModel]] = {name: pair[0] for name, pair in _MODELS.items()}
TRANSFORMS: dict[str, type[BaseModel]] = {name: pair[1] for name, pair in _MODELS.items()}

if TYPE_CHECKING:

    class _AnyTransform(_TransformTarget, _Transform):
        """What every transform model is: a target of its format, with values."""

    AnyTransform: TypeAlias = _AnyTransform
    TransformTarget: TypeAlias = _TransformTarget
    TransformWarningCode: TypeAlias = str
    TransformMethod: TypeAlias = str
    BlendMethod: TypeAlias = str
    Weights: TypeAlias = list[list[float]] | np.ndarray
    Matrices: TypeAlias = list[list[list[float]]] | np.ndarray
    FloatList: TypeAlias = list[float] | np.ndarray
else:
    Matrices = list[list[list[float]]]
    FloatList = list[float]
    AnyTransform = _union(list(TRANSFORMS.values()), "Transform")
    TransformTarget = _union(list(TRANSFORM_TARGETS.values()), "TransformTarget")
    TransformWarningCode = value_set(
        "TransformWarningCode",
        ("gimbal_lock", "normalized", "angle_looks_like_degrees", "not_rigid", "more_warnings"),
        "gimbal_lock: an Euler output lost a degree of freedom and angles[2] was set to 0. normalized: the input "
        "was projected onto a rigid transform (the defect is in the message). angle_looks_like_degrees: a radian "
        "input above 2 pi. not_rigid: a linear blend whose matrix is no rigid transform (its determinant and "
        "defect are in the message). more_warnings: the list was cut short.",
    )
    TransformMethod = value_set(
        "TransformInterpolationMethod",
        rigid.TRANSFORM_METHODS,
        "sclerp: screw linear interpolation, the constant-speed screw motion between keys (pytransform3d's "
        "ScLERP). slerp: the rotation by slerp and the translation by lerp, decoupled.",
    )
    BlendMethod = value_set(
        "BlendMethod",
        rigid.BLEND_METHODS,
        "dlb: Kavan et al.'s dual-quaternion linear blending, each bone flipped into the hemisphere of the row's "
        "heaviest bone. linear: the weighted sum of the bones' matrices, returned as it is (the candy-wrapper).",
    )


def _weights_array(value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
    """A weight matrix that came as an .npy part: (M, K), finite, taken as it is."""
    if not isinstance(value, np.ndarray):
        return handler(value)
    if value.ndim != 2 or 0 in value.shape:
        raise PydanticCustomError(
            "array_shape",
            "Expected weights of shape (M, K) (M, K > 0), got an array of shape {shape}",
            {"shape": str(value.shape)},
        )
    if not np.isfinite(value).all():
        raise PydanticCustomError("finite_number", "Expected finite numbers, got a non-finite weight", {})
    return value


if not TYPE_CHECKING:
    Weights = Annotated[
        list[Annotated[list[Finite], Len(1, None), FAIL_FAST]],
        Len(1, None),
        FAIL_FAST,
        WrapValidator(_weights_array),
        Field(description="One row of K weights (one per bone) for each of M blended transforms."),
    ]


class TransformWarning(_Model):
    """Something the client should know about an answer that is nonetheless right."""

    code: TransformWarningCode
    index: int | None = Field(description="The position in its batch, or null for a single transform.")
    message: str


_Z90: dict[str, Any] = {
    "format": "pose",
    "rotation": {"format": "axis_angle", "axis": [0, 0, 1], "angle": 90, "unit": "deg"},
}


class TransformConvertRequest(_Model):
    transform: AnyTransform
    to: TransformTarget = Field(description="Target format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "transform": {**_Z90, "translation": [1, 2, 3]},
                    "to": {"format": "transform_matrix", "convention": "column_vectors"},
                }
            ]
        }
    )


class TransformComposeRequest(_Model):
    transforms: Annotated[list[AnyTransform], Len(1, None), FAIL_FAST] = Field(
        description="Applied in list order: transforms[0] first (the matrix product T_n ... T_1). Each holds one "
        "transform or a batch of one common N; single ones broadcast. All of one dimension."
    )
    to: TransformTarget | None = Field(None, description="Defaults to the first transform's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "transforms": [
                        {**_Z90, "translation": [1, 0, 0]},
                        {"format": "exp_coords", "exp_coords": [0, 0, 0, 0, 0, 2]},
                    ]
                }
            ]
        }
    )


class TransformInverseRequest(_Model):
    transform: AnyTransform
    to: TransformTarget | None = Field(None, description="Defaults to the transform's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"transform": {"format": "transform_matrix_2d", "matrix": [[0, -1, 1], [1, 0, 2], [0, 0, 1]]}}]
        }
    )


class TransformApplyRequest(_Model):
    transform: AnyTransform
    points: Vectors | None = Field(None, description="Points, moved by the whole transform: R p + t.")
    vectors: Vectors | None = Field(None, description="Directions, turned only: R v.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"transform": {**_Z90, "translation": [1, 2, 3]}, "points": [[1, 0, 0]], "vectors": [1, 0, 0]}]
        }
    )

    @model_validator(mode="after")
    def _something_to_move(self) -> TransformApplyRequest:
        if self.points is None and self.vectors is None:
            raise ValueError("Expected `points`, `vectors` or both, got neither")
        return self


class TransformApplyResponse(_Model):
    points: Vectors | None = Field(description="The moved points, in the shape sent; null when none were sent.")
    vectors: Vectors | None = Field(description="The turned vectors, in the shape sent; null when none were sent.")
    warnings: list[TransformWarning] = Field(
        description="The transform's warnings (`normalized`, `angle_looks_like_degrees`)."
    )


class TransformChangeFrameRequest(_Model):
    transform: AnyTransform = Field(
        description="Transforms in frame A, which they must state: a pose through its rotation's `axes` or "
        "`preset`, the other formats through their own. 3D formats only."
    )
    points: Vectors | None = Field(
        None, description="Points in frame A, [x, y, z] or a batch; the frames share their origin."
    )
    vectors: Vectors | None = Field(None, description="Directions in frame A, [x, y, z] or a batch.")
    to: TransformTarget = Field(
        description="Frame B (stated as frame A is: required), and the format of the reply; a pose's rotation "
        "comes back in its preset's storage conventions."
    )
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "transform": {
                        "format": "pose",
                        "rotation": {
                            "format": "quaternion",
                            "quaternion": [0, 0.7071067811865476, 0, 0.7071067811865476],
                            "preset": "unity",
                        },
                        "translation": [1, 2, 3],
                    },
                    "points": [[0, 0, 1]],
                    "to": {"format": "pose", "rotation": {"format": "quaternion", "preset": "ros"}},
                }
            ]
        }
    )


class TransformChangeFrameResponse(_Model):
    transform: AnyTransform = Field(description="The same physical transforms, in frame B, in the `to` format.")
    points: Vectors | None = Field(description="The points in frame B (null when none were sent).")
    vectors: Vectors | None = Field(description="The directions in frame B (null when none were sent).")
    change_of_basis: list[list[float]] = Field(
        description="C (3x3, rows), with p_B = C p_A. Transforms map as R_B = C R_A C^T and t_B = C t_A: as 4x4 "
        "matrices, T_B = diag(C, 1) T_A diag(C, 1)^T."
    )
    warnings: list[TransformWarning]


class TransformDistanceRequest(_Model):
    a: AnyTransform
    b: AnyTransform
    unit: Unit = "rad"
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "a": {"format": "exp_coords", "exp_coords": [0, 0, 0, 0, 0, 0]},
                    "b": {**_Z90, "translation": [3, 4, 0]},
                    "unit": "deg",
                }
            ]
        }
    )


class TransformDistanceResponse(_Model):
    angle: AngleValue = Field(
        description="The rotation angle of a^-1 b, in [0, pi] rad or [0, 180] deg; a list for batches."
    )
    translation: AngleValue = Field(
        description="The length of the translation of a^-1 b, |t_b - t_a|; a list for batches."
    )
    unit: Unit
    warnings: list[TransformWarning] = Field(
        description="The warnings of `a`, then of `b` (`normalized`, `angle_looks_like_degrees`), each naming its "
        "input."
    )


class TransformMeanRequest(_Model):
    transform: AnyTransform = Field(description="The transforms to average, usually a batch.")
    weights: Numbers | None = Field(None, description="One non-negative weight per transform; equal by default.")
    to: TransformTarget | None = Field(None, description="Defaults to the transform's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "transform": {
                        "format": "pose",
                        "rotation": {
                            "format": "axis_angle",
                            "axis": [[0, 0, 1], [0, 0, 1]],
                            "angle": [0, 90],
                            "unit": "deg",
                        },
                        "translation": [[0, 0, 0], [2, 0, 0]],
                    },
                    "weights": [1, 1],
                }
            ]
        }
    )


class TransformResponse(_Model):
    transform: AnyTransform
    warnings: list[TransformWarning]


class TransformKeyframe(_Model):
    time: Finite = Field(description="Keyframe time; strictly increasing along the list.")
    transform: AnyTransform = Field(description="One transform (not a batch).")


class TransformInterpolateRequest(_Model):
    keyframes: Annotated[list[TransformKeyframe], Len(2, None), FAIL_FAST] | None = Field(
        None, description="At least two keyframes with strictly increasing times. Or give `start` and `end`."
    )
    start: AnyTransform | None = Field(None, description="With `end`, instead of keyframes: times 0 and 1.")
    end: AnyTransform | None = None
    method: TransformMethod = Field("sclerp", description="The interpolation method (see each value).")
    samples: Annotated[int, Field(strict=True, ge=2)] | None = Field(
        None, description="Number of evenly spaced times over [first, last] time, endpoints included."
    )
    times: Numbers | None = Field(None, description="Explicit sample times, each within [first, last] keyframe time.")
    path: InterpolationPath = Field(
        "shortest",
        description="shortest: flip each key's quaternion into the hemisphere of the one before, so that no segment "
        "turns by more than 180 degrees. direct: keep the signs as given (pytransform3d's ScLERP).",
    )
    to: TransformTarget | None = Field(None, description="Defaults to the first keyframe's format and conventions.")
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "start": {
                        "format": "pose",
                        "rotation": {"format": "quaternion", "quaternion": [1, 0, 0, 0]},
                        "translation": [0, 0, 0],
                    },
                    "end": {**_Z90, "translation": [0, 0, 4]},
                    "method": "sclerp",
                    "samples": 3,
                }
            ]
        }
    )

    @model_validator(mode="after")
    def _one_of_each(self) -> TransformInterpolateRequest:
        check_keyframes_and_samples(self.keyframes, self.start, self.end, self.samples, self.times)
        return self


class TransformInterpolateResponse(_Model):
    times: list[float] = Field(description="The sample times.")
    transforms: AnyTransform = Field(description="One transform per sample time, as a batch.")
    method: TransformMethod
    path: InterpolationPath
    warnings: list[TransformWarning]


class BlendRequest(_Model):
    bones: AnyTransform = Field(description="The K bone transforms, a batch (or one transform: K = 1).")
    weights: Weights
    method: BlendMethod = Field("dlb", description="How the bones are blended (see each value).")
    points: Vectors | None = Field(
        None,
        description="Points to skin: one per row of weights (M), or one for every row. With points the reply holds "
        "the skinned points instead of the blended transforms.",
    )
    to: TransformTarget | None = Field(
        None, description="For dlb: the blended transforms' format; defaults to the bones' format and conventions."
    )
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "bones": {
                        "format": "pose",
                        "rotation": {
                            "format": "axis_angle",
                            "axis": [[1, 0, 0], [1, 0, 0]],
                            "angle": [0, 180],
                            "unit": "deg",
                        },
                        "translation": [[0, 0, 0], [0, 0, 0]],
                    },
                    "weights": [[1, 1]],
                    "method": "dlb",
                    "points": [[2, 0, 1]],
                }
            ]
        }
    )


class BlendResponse(_Model):
    method: BlendMethod
    transforms: AnyTransform | None = Field(
        description="dlb without points: the M blended transforms, a batch. Otherwise null."
    )
    matrices: Matrices | None = Field(
        description="linear without points: the M blended homogeneous matrices (column vectors) as they are, in "
        "general no rigid transform. Otherwise null."
    )
    determinants: FloatList | None = Field(
        description="linear: the determinant of each blended matrix's rotation block (1 for a rotation). "
        "Otherwise null."
    )
    points: Vectors | None = Field(description="With points: the M skinned points. Otherwise null.")
    warnings: list[TransformWarning]
