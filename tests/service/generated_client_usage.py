"""What a client programmer writes against the client generated from openapi/openapi.json.

test_generated_client.py copies this file next to the generated package ``generated_rotation_client``, type-checks both
with ``mypy --strict`` and runs ``main`` against the app; it does not import without that package. No cast or
``type: ignore`` here: each would hide the schema problem this file is meant to show.
"""

from __future__ import annotations

import json
import math
from typing import TypeGuard

from generated_rotation_client import Client
from generated_rotation_client.api.interpolation import interpolate
from generated_rotation_client.api.rotations import convert
from generated_rotation_client.api.rotations import random as random_rotations
from generated_rotation_client.models import (
    AngleUnit,
    AxisAngleOutput,
    AxisAngleTarget,
    ConvertRequest,
    EulerFrame,
    EulerInput,
    EulerOutput,
    EulerSequence,
    EulerTarget,
    InterpolateRequest,
    InterpolateResponse,
    InterpolationMethod,
    Keyframe,
    Problem,
    QuaternionInput,
    QuaternionOutput,
    QuaternionTarget,
    RandomRequest,
    RandomResponse,
    RotationResponse,
    WarningCode,
)

HALF = math.sqrt(0.5)
#: A quarter turn about z, scalar first (the default order).
QUARTER_TURN_Z = [HALF, 0.0, 0.0, HALF]


def single(value: list[float] | list[list[float]]) -> TypeGuard[list[float]]:
    """Whether a value field holds one rotation: its type is the union of one and a batch."""
    return not any(isinstance(item, list) for item in value)


def batch(value: list[float] | list[list[float]]) -> TypeGuard[list[list[float]]]:
    return all(isinstance(item, list) for item in value)


def close(actual: list[float], expected: list[float]) -> bool:
    return len(actual) == len(expected) and all(
        math.isclose(a, e, abs_tol=1e-9) for a, e in zip(actual, expected, strict=True)
    )


def to_euler(client: Client) -> EulerOutput:
    """(a) The minimal quaternion, without ``normalize`` or ``order``, to ZYX Euler angles in degrees."""
    request = ConvertRequest(
        rotation=QuaternionInput(format_="quaternion", quaternion=QUARTER_TURN_Z),
        to=EulerTarget(format_="euler", sequence=EulerSequence.ZYX, frame=EulerFrame.INTRINSIC, unit=AngleUnit.DEG),
    )
    detailed = convert.sync_detailed(client=client, body=request)
    reply = detailed.parsed
    assert isinstance(reply, RotationResponse), (detailed.status_code, detailed.content)
    # The model holds the whole reply: nothing dropped, nothing added.
    assert reply.to_dict() == json.loads(detailed.content), detailed.content
    assert reply.warnings == []
    euler = reply.rotation
    assert isinstance(euler, EulerOutput), euler
    assert single(euler.angles) and close(euler.angles, [90.0, 0.0, 0.0]), euler.angles
    return euler


def interpolate_in(client: Client, euler: EulerOutput) -> InterpolateResponse:
    """(b) and (c): slerp between two keyframes, the samples in the conventions of ``euler``, passed on unchanged."""
    target = EulerTarget(format_=euler.format_, sequence=euler.sequence, frame=euler.frame, unit=euler.unit)
    request = InterpolateRequest(
        keyframes=[
            Keyframe(time=0.0, rotation=QuaternionInput(format_="quaternion", quaternion=[1.0, 0.0, 0.0, 0.0])),
            Keyframe(time=1.0, rotation=QuaternionInput(format_="quaternion", quaternion=QUARTER_TURN_Z)),
        ],
        samples=3,
        method=InterpolationMethod.SLERP,
        to=target,
    )
    detailed = interpolate.sync_detailed(client=client, body=request)
    reply = detailed.parsed
    assert isinstance(reply, InterpolateResponse), (detailed.status_code, detailed.content)
    assert reply.to_dict() == json.loads(detailed.content), detailed.content
    assert close(reply.times, [0.0, 0.5, 1.0]), reply.times
    rotations = reply.rotations
    assert isinstance(rotations, EulerOutput), rotations
    assert (rotations.sequence, rotations.frame, rotations.unit) == (euler.sequence, euler.frame, euler.unit)
    assert batch(rotations.angles), rotations.angles
    assert close([angles[0] for angles in rotations.angles], [0.0, 45.0, 90.0]), rotations.angles

    # The reply's method and path go back into a request as they came.
    again = InterpolateRequest(keyframes=request.keyframes, times=[0.25], method=reply.method, path=reply.path)
    assert isinstance(interpolate.sync(client=client, body=again), InterpolateResponse)
    return reply


def back_to_quaternion(client: Client, euler: EulerOutput) -> QuaternionOutput:
    """(c) A reply's rotation, field by field, is a request's rotation."""
    request = ConvertRequest(
        rotation=EulerInput(
            format_=euler.format_, angles=euler.angles, sequence=euler.sequence, frame=euler.frame, unit=euler.unit
        ),
        to=QuaternionTarget(format_="quaternion"),
    )
    reply = convert.sync(client=client, body=request)
    assert isinstance(reply, RotationResponse), reply
    quaternion = reply.rotation
    assert isinstance(quaternion, QuaternionOutput), quaternion
    assert single(quaternion.quaternion) and close(quaternion.quaternion, QUARTER_TURN_Z), quaternion.quaternion
    return quaternion


def random_and_again(client: Client) -> AxisAngleOutput:
    """Random rotations without a seed, then the same ones again from the seed the reply gives."""
    target = AxisAngleTarget(format_="axis_angle", unit=AngleUnit.DEG)
    reply = random_rotations.sync(client=client, body=RandomRequest(count=2, to=target))
    assert isinstance(reply, RandomResponse), reply
    rotations = reply.rotation
    assert isinstance(rotations, AxisAngleOutput), rotations
    assert batch(rotations.axis) and len(rotations.axis) == 2, rotations.axis
    again = random_rotations.sync(client=client, body=RandomRequest(count=2, seed=reply.seed, to=target))
    assert isinstance(again, RandomResponse) and again.to_dict() == reply.to_dict(), again
    return rotations


def warnings_and_problems(client: Client) -> None:
    """A warning's code is an enum member; an error reply is a ``Problem``."""
    tilted = ConvertRequest(
        rotation=QuaternionInput(format_="quaternion", quaternion=[HALF, 0.0, HALF, 0.0]),
        to=EulerTarget(format_="euler", sequence=EulerSequence.ZYX, frame=EulerFrame.INTRINSIC),
    )
    reply = convert.sync(client=client, body=tilted)
    assert isinstance(reply, RotationResponse), reply
    assert [(w.code, w.index) for w in reply.warnings] == [(WarningCode.GIMBAL_LOCK, None)], reply.warnings

    off_unit = ConvertRequest(
        rotation=QuaternionInput(format_="quaternion", quaternion=[2.0, 0.0, 0.0, 0.0]),
        to=QuaternionTarget(format_="quaternion"),
    )
    problem = convert.sync(client=client, body=off_unit)
    assert isinstance(problem, Problem), problem
    assert (problem.status, problem.type_) == (422, "urn:rotation-service:problem:invalid-rotation"), problem


def main(client: Client) -> None:
    euler = to_euler(client)
    interpolate_in(client, euler)
    back_to_quaternion(client, euler)
    random_and_again(client)
    warnings_and_problems(client)
