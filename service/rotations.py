"""Glue between the API models and the core: model to array, core errors to problems, array to JSON.

Routes call these so they stay thin. Nothing here does rotation math.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Iterator, Sequence

import numpy as np

import core
from service.models import Warning as ApiWarning
from service.problems import ProblemError
from service.settings import Settings

#: Warnings listed one by one per code; beyond this a single `more_warnings` entry counts the rest.
MAX_WARNINGS_PER_CODE = 20

Loc = Sequence[str | int]

INVALID_ROTATION = "urn:rotation-service:problem:invalid-rotation"

#: What the core measures as each format's defect.
DEFECTS = {"quaternion": "| |q| - 1 |", "complex_2d": "| |z| - 1 |", "spinor_2d": "| |s| - 1 |",
           "axis_angle": "| |axis| - 1 |", "matrix": "|M^T M - I|", "matrix_2d": "|M^T M - I|"}


@contextmanager
def core_errors(loc: Loc, *, single: bool | dict[str, bool] | None = None,
                rename: dict[str, str] | None = None) -> Iterator[None]:
    """Turn a core RotationError into a 422 problem located at ``loc`` (plus the field and batch index).

    ``single`` says the input held one item, so no batch index is added; a dict
    says it per core field. ``rename`` maps a core argument name to the request
    field that carried it.
    """
    try:
        yield
    except core.RotationError as error:
        where = [*loc]
        field = (rename or {}).get(error.field, error.field)
        # "rotation" names the whole input, which a nested loc already ends with
        if field and field != (where[-1] if where else None) and not (field == "rotation" and len(where) > 1):
            where.append(field)
        one = single.get(error.field, False) if isinstance(single, dict) else single
        if error.index is not None and not one:
            where.append(error.index)
        raise invalid(where, error.message, interpolation=isinstance(error, core.InterpolationError)) from None


def invalid(loc: Loc, message: str, *, interpolation: bool = False) -> ProblemError:
    """A 422 problem for an invalid rotation (or interpolation) at ``loc``."""
    return ProblemError(422, "Invalid interpolation" if interpolation else "Invalid rotation", message,
                        errors=[{"loc": [*loc], "message": message}], type=INVALID_ROTATION)


def check_batch(length: int, loc: Loc, settings: Settings) -> None:
    """Refuse a batch dimension above MAX_BATCH with 413."""
    if length > settings.max_batch:
        message = f"Expected at most {settings.max_batch} items (MAX_BATCH), got {length}"
        raise ProblemError(413, "Batch too large", message, errors=[{"loc": [*loc], "message": message}],
                           type="urn:rotation-service:problem:batch-too-large")


def decode(rotation: Any, loc: Loc, settings: Settings) -> core.Decoded:
    """Validate a rotation model with the core and take it to its hub."""
    with core_errors(loc, single=not rotation.is_batch()):
        decoded = core.decode(rotation.format, rotation.values(), rotation.conventions(),
                              tolerance=settings.tolerance, normalize=rotation.normalize)
    check_batch(decoded.hub.shape[0], loc, settings)
    return decoded


def vectors(value: Any, dimension: int, loc: Loc, settings: Settings) -> tuple[np.ndarray, bool]:
    with core_errors(loc, single=True):
        array, single = core.check_vectors(value, dimension, name=str(loc[-1]))
    check_batch(array.shape[0], loc, settings)
    return array, single


def spec_of(model: Any) -> tuple[str, dict[str, str]]:
    """The format and conventions of a rotation or target model."""
    return model.format, model.conventions()


def encode(hub: np.ndarray, dimension: int, spec: tuple[str, dict[str, str]], *, single: bool, loc: Loc,
           settings: Settings) -> core.Encoded:
    with core_errors(loc, single=single):
        return core.encode(hub, dimension, spec[0], spec[1], single=single, tolerance=settings.tolerance)


def finite(values: np.ndarray, loc: Loc) -> np.ndarray:
    """Refuse a result that overflowed (finite inputs near the float limit): JSON would carry null."""
    if not np.isfinite(values).all():
        raise invalid(loc, "Expected values whose result fits a 64-bit float, got an overflow")
    return values


def rotation_json(encoded: core.Encoded, loc: Loc = ("body",)) -> dict[str, Any]:
    """A rotation object with every convention explicit, values as contiguous arrays for orjson.

    ``loc`` names the input blamed if a value overflowed.
    """
    body: dict[str, Any] = {"format": encoded.format}
    for name, value in encoded.values.items():
        finite(np.asarray(value), loc)
        body[name] = np.ascontiguousarray(value) if isinstance(value, np.ndarray) and value.ndim else float(value)
    body.update(encoded.conventions)
    return body


def _listed(code: str, indices: np.ndarray, single: bool, message) -> list[dict[str, Any]]:
    if single:
        return [{"code": code, "index": None, "message": message(0)}] if indices.size else []
    shown = [{"code": code, "index": int(i), "message": message(int(i))} for i in indices[:MAX_WARNINGS_PER_CODE]]
    if indices.size > MAX_WARNINGS_PER_CODE:
        rest = indices.size - MAX_WARNINGS_PER_CODE
        shown.append({"code": "more_warnings", "index": None,
                      "message": f"{rest} more `{code}` warnings are not listed"})
    return shown


def input_warnings(decoded: core.Decoded, format: str, settings: Settings, what: str = "rotation"
                   ) -> list[dict[str, Any]]:
    """`normalized` and `angle_looks_like_degrees` warnings for one decoded input."""
    found: list[dict[str, Any]] = []
    if decoded.defect is not None:
        beyond = np.flatnonzero(decoded.defect > settings.tolerance)
        defect = decoded.defect
        found += _listed("normalized", beyond, decoded.single, lambda i: (
            f"The {what} was normalized: {DEFECTS.get(format, 'its defect')} = {defect[i]:.6g} exceeded the "
            f"tolerance {settings.tolerance:g}"))
    if decoded.radians_look_like_degrees is not None:
        large = np.flatnonzero(decoded.radians_look_like_degrees)
        found += _listed("angle_looks_like_degrees", large, decoded.single, lambda i: (
            f"The {what} has an angle above 2 pi in `unit: rad`; if it is in degrees, send `unit: deg`"))
    return found


def output_warnings(encoded: core.Encoded, single: bool) -> list[dict[str, Any]]:
    if encoded.gimbal_locked is None:
        return []
    locked = np.flatnonzero(encoded.gimbal_locked)
    sequence = encoded.conventions.get("sequence", "")
    proper = sequence[0] == sequence[2] if sequence else False
    middle = "0 or 180 degrees" if proper else "+-90 degrees"
    return _listed("gimbal_lock", locked, single, lambda i: (
        f"Gimbal lock: the middle angle is {middle}, so only the sum or difference of angles[0] and angles[2] "
        f"is defined; angles[2] (about {sequence[2] if sequence else '?'}) was set to 0"))


def rotation_response(encoded: core.Encoded, single: bool, warnings: list[dict[str, Any]],
                      loc: Loc = ("body",)) -> dict[str, Any]:
    return {"rotation": rotation_json(encoded, loc), "warnings": warnings + output_warnings(encoded, single)}


__all__ = ["ApiWarning", "check_batch", "core_errors", "decode", "encode", "input_warnings", "rotation_response",
           "spec_of", "vectors"]
