"""A typed Python client of the Rotation Service, over HTTP (httpx) with numpy arrays.

Conventions are the service's: rotations are active and right-handed; quaternions are Hamilton quaternions,
``wxyz`` unless ``order="xyzw"``; matrices act on column vectors (v' = M v) unless ``convention="row_vectors"``;
angles are in radians unless ``unit="deg"``; Euler angles need an explicit ``sequence`` and ``frame``
(``intrinsic`` or ``extrinsic``), and letter case never carries meaning. A batch has a leading axis.

    with RotationClient("http://127.0.0.1:8000") as client:
        q = Rotations.of("quaternion", [[1, 0, 0, 0], [0, 0, 0, 1]])
        result = client.convert(q, Target("euler", sequence="ZYX", frame="intrinsic", unit="deg"))
        result.rotation.array  # (2, 3) float64

Every non-2xx reply raises ``RotationServiceError``.
"""

from rotation_client._client import AsyncRotationClient, RotationClient
from rotation_client._errors import RotationServiceError
from rotation_client._model import (
    Catalogue,
    ConventionInfo,
    DistanceResult,
    FormatInfo,
    InterpolationResult,
    Limits,
    RandomResult,
    ReplyWarning,
    RotationResult,
    Rotations,
    Target,
    VectorsResult,
)

__all__ = [
    "AsyncRotationClient",
    "Catalogue",
    "ConventionInfo",
    "DistanceResult",
    "FormatInfo",
    "InterpolationResult",
    "Limits",
    "RandomResult",
    "ReplyWarning",
    "RotationClient",
    "RotationResult",
    "RotationServiceError",
    "Rotations",
    "Target",
    "VectorsResult",
]
