"""Each endpoint as a ``Plan``: its request document, the operands that split alike, and its result."""

from __future__ import annotations

from collections.abc import Sequence
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from rotation_client._model import (
    DistanceResult,
    FloatArray,
    InterpolationResult,
    RandomResult,
    ReplyWarning,
    RotationResult,
    Rotations,
    Target,
    VectorsResult,
    as_float64,
)
from rotation_client._protocol import Plan, batch_length, rotation_json, target_json


def rotations_from(document: dict[str, Any]) -> Rotations:
    """A reply's rotation object: strings (besides ``format``) are its conventions, the rest its values."""
    values = {k: as_float64(v) for k, v in document.items() if k != "format" and not isinstance(v, str)}
    conventions = {k: v for k, v in document.items() if k != "format" and isinstance(v, str)}
    return Rotations(document["format"], MappingProxyType(values), MappingProxyType(conventions))


def warnings_from(items: list[dict[str, Any]]) -> tuple[ReplyWarning, ...]:
    return tuple(ReplyWarning(w["code"], w.get("index"), w["message"]) for w in items)


def rotation_result(document: dict[str, Any]) -> RotationResult:
    return RotationResult(rotations_from(document["rotation"]), warnings_from(document["warnings"]))


def _with_to(document: dict[str, Any], to: Target | None) -> dict[str, Any]:
    return document if to is None else {**document, "to": target_json(to)}


def convert(rotation: Rotations, to: Target) -> Plan[RotationResult]:
    return Plan(
        "/v1/convert",
        lambda part: {"rotation": rotation_json(rotation, part), "to": target_json(to)},
        rotation_result,
        (batch_length(rotation),),
    )


def inverse(rotation: Rotations, to: Target | None) -> Plan[RotationResult]:
    return Plan(
        "/v1/inverse",
        lambda part: _with_to({"rotation": rotation_json(rotation, part)}, to),
        rotation_result,
        (batch_length(rotation),),
    )


def compose(rotations: Sequence[Rotations], to: Target | None) -> Plan[RotationResult]:
    members = tuple(rotations)
    return Plan(
        "/v1/compose",
        lambda part: _with_to({"rotations": [rotation_json(r, part) for r in members]}, to),
        rotation_result,
        tuple(batch_length(r) for r in members),
    )


def _vectors_length(vectors: FloatArray) -> int | None:
    return len(vectors) if vectors.ndim == 2 else None


def _cut(vectors: FloatArray, part: slice | None) -> FloatArray:
    return vectors[part] if part is not None and vectors.ndim == 2 else vectors


def apply(rotation: Rotations, vectors: npt.ArrayLike) -> Plan[VectorsResult]:
    points = as_float64(vectors)
    return Plan(
        "/v1/apply",
        lambda part: {"rotation": rotation_json(rotation, part), "vectors": _cut(points, part)},
        lambda reply: VectorsResult(as_float64(reply["vectors"]), warnings_from(reply.get("warnings", []))),
        (batch_length(rotation), _vectors_length(points)),
    )


def _distance(reply: dict[str, Any]) -> DistanceResult:
    angle = reply["angle"]
    angles = float(angle) if np.ndim(angle) == 0 else as_float64(angle)
    return DistanceResult(angles, reply["unit"], warnings_from(reply.get("warnings", [])))


def distance(a: Rotations, b: Rotations, unit: str) -> Plan[DistanceResult]:
    return Plan(
        "/v1/distance",
        lambda part: {"a": rotation_json(a, part), "b": rotation_json(b, part), "unit": unit},
        _distance,
        (batch_length(a), batch_length(b)),
    )


def from_vectors(source: npt.ArrayLike, target: npt.ArrayLike, to: Target | None) -> Plan[RotationResult]:
    start, end = as_float64(source), as_float64(target)
    return Plan(
        "/v1/from-vectors",
        lambda part: _with_to({"source": _cut(start, part), "target": _cut(end, part)}, to),
        rotation_result,
        (_vectors_length(start), _vectors_length(end)),
    )


def _given(**fields: Any) -> dict[str, Any]:
    return {key: value for key, value in fields.items() if value is not None}


def random(count: int | None, seed: int | None, dimension: int | None, to: Target | None) -> Plan[RandomResult]:
    def parse(reply: dict[str, Any]) -> RandomResult:
        result = rotation_result(reply)
        return RandomResult(result.rotation, result.warnings, int(reply["seed"]))

    document = _with_to(_given(count=count, seed=seed, dimension=dimension), to)
    return Plan("/v1/random", lambda part: document, parse)


def mean(rotation: Rotations, weights: npt.ArrayLike | None, to: Target | None) -> Plan[RotationResult]:
    given = None if weights is None else as_float64(weights)
    document = _with_to(_given(rotation=rotation_json(rotation), weights=given), to)
    return Plan("/v1/mean", lambda part: document, rotation_result)


def _keyframe(rotations: Rotations, i: int) -> dict[str, Any]:
    return {**rotation_json(rotations), **{name: values[i] for name, values in rotations.values.items()}}


def interpolate(
    keyframes: Rotations,
    key_times: npt.ArrayLike,
    *,
    samples: int | None,
    times: npt.ArrayLike | None,
    method: str,
    path: str,
    to: Target | None,
) -> Plan[InterpolationResult]:
    """Keyframes always travel as JSON (the server takes no binary keyframes); ``times`` may go binary."""
    key_times = as_float64(key_times)
    frames = [{"time": float(t), "rotation": _keyframe(keyframes, i)} for i, t in enumerate(key_times)]
    given = None if times is None else as_float64(times)
    document = _with_to(_given(keyframes=frames, samples=samples, times=given, method=method, path=path), to)

    def parse(reply: dict[str, Any]) -> InterpolationResult:
        return InterpolationResult(
            as_float64(reply["times"]),
            rotations_from(reply["rotations"]),
            reply["method"],
            reply["path"],
            warnings_from(reply["warnings"]),
        )

    return Plan("/v1/interpolate", lambda part: document, parse, json_only=("keyframes",))
