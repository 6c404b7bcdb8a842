"""Pure, batched numpy rotation math for 2D and 3D. Knows nothing of HTTP.

Hubs: every 3D format converts to and from unit quaternions ``(w, x, y, z)``
(rows of shape (N, 4)); every 2D format to and from unit complex numbers
``(cos t, sin t)`` (rows of shape (N, 2)). :func:`decode` and :func:`encode`
move any format to and from its hub; the operations work on hubs.

Conventions (each module's docstring has the details):

* active rotations, right-handed, angles counter-clockwise;
* matrices act on column vectors (``v' = M v``) unless ``convention='row_vectors'``;
* quaternions are Hamilton, ``q p q*``, ``p q`` applies ``q`` first; output
  is canonical (``w > 0``, or ``w = 0`` and the first non-zero of x, y, z positive);
* Euler ``angles[i]`` is about ``sequence[i]``; ``frame`` says intrinsic or extrinsic;
  sequences are upper case (any case is accepted and upper-cased);
* conventions are checked once, by :func:`spec`, into a :class:`Spec` that
  :func:`decode`, :func:`encode` and :func:`lerp_keyframes` trust;
* a 3D rotation may state its coordinate frame (``axes``, three letters such as
  ``FLU``; see ``core._frames``), and a ``preset`` (``core._presets``) fills in an
  ecosystem's frame and storage conventions; :func:`change_frame` moves hub
  rotations between frames;
* every error is a :class:`RotationError` whose message reads "Expected ..., got ...".
"""

from ._arrays import DEFAULT_TOLERANCE, UNITS, as_batch, from_radians, to_radians, wrap_angle
from ._axis_angle import (
    HALF_TURN_TOLERANCE,
    axis_angle_from_quaternion,
    mrp_from_quaternion,
    quaternion_from_axis_angle,
    quaternion_from_mrp,
    quaternion_from_rotation_vector,
    rotation_vector_from_quaternion,
)
from ._codec import (
    FORMATS,
    change_frame,
    convert,
    decode,
    encode,
    get_format,
    lerp_keyframes,
    spec,
    to_dimension,
    with_axes,
)
from ._errors import (
    ConventionError,
    DimensionError,
    InterpolationError,
    InvalidRotationError,
    NonFiniteError,
    RotationError,
    ShapeError,
)
from ._euler import (
    FRAMES,
    GIMBAL_LOCK_TOLERANCE,
    PROPER_EULER,
    SEQUENCES,
    TAIT_BRYAN,
    euler_from_quaternion,
    quaternion_from_euler,
)
from ._frames import (
    FRAME_LETTERS,
    Frame,
    change_of_basis,
    check_axes,
    frame_of,
    quaternions_in_frame,
    vectors_in_frame,
)
from ._matrix import MATRIX_CONVENTIONS, orthogonality_defect, project_to_rotation, quaternion_from_matrix
from ._native import KERNEL_THREADS, KERNELS
from ._operations import (
    DIMENSIONS,
    MAX_SEED,
    apply,
    check_vectors,
    compose,
    distance,
    equal,
    from_two_vectors,
    hub_width,
    inverse,
    mean,
    random,
)
from ._planar import (
    angle_from_complex,
    complex_conjugate,
    complex_from_angle,
    complex_from_components,
    complex_from_matrix_2d,
    complex_from_quaternion,
    complex_from_spinor,
    complex_multiply,
    matrix_2d_from_complex,
    quaternion_from_complex,
    spinor_from_complex,
    tilt_of_quaternion,
)
from ._presets import PRESETS, Preset
from ._quaternion import (
    QUATERNION_ORDERS,
    canonical,
    components_from_quaternion,
    matrix_from_quaternion,
    quaternion_angle,
    quaternion_conjugate,
    quaternion_distance,
    quaternion_from_components,
    quaternion_mean,
    quaternion_multiply,
    quaternions_equal,
    random_quaternions,
    rotate_vectors,
)
from ._table import Convention, Decoded, Encoded, Format, LerpRule, Spec, ValueField
from .interpolate import METHODS as INTERPOLATION_METHODS
from .interpolate import PATHS, Interpolator, interpolate_spinors, make_interpolator

# Listed, not computed, so that linters and type checkers see the re-exports; `interpolate` is the subpackage.
__all__ = [
    "Convention",
    "ConventionError",
    "DEFAULT_TOLERANCE",
    "DIMENSIONS",
    "Decoded",
    "DimensionError",
    "Encoded",
    "FORMATS",
    "FRAMES",
    "FRAME_LETTERS",
    "Format",
    "Frame",
    "GIMBAL_LOCK_TOLERANCE",
    "KERNELS",
    "KERNEL_THREADS",
    "HALF_TURN_TOLERANCE",
    "INTERPOLATION_METHODS",
    "InterpolationError",
    "Interpolator",
    "InvalidRotationError",
    "LerpRule",
    "MATRIX_CONVENTIONS",
    "MAX_SEED",
    "NonFiniteError",
    "PATHS",
    "PRESETS",
    "PROPER_EULER",
    "Preset",
    "QUATERNION_ORDERS",
    "RotationError",
    "SEQUENCES",
    "ShapeError",
    "Spec",
    "TAIT_BRYAN",
    "UNITS",
    "ValueField",
    "angle_from_complex",
    "apply",
    "as_batch",
    "axis_angle_from_quaternion",
    "canonical",
    "change_frame",
    "change_of_basis",
    "check_axes",
    "check_vectors",
    "complex_conjugate",
    "complex_from_angle",
    "complex_from_components",
    "complex_from_matrix_2d",
    "complex_from_quaternion",
    "complex_from_spinor",
    "complex_multiply",
    "components_from_quaternion",
    "compose",
    "convert",
    "decode",
    "distance",
    "encode",
    "equal",
    "euler_from_quaternion",
    "frame_of",
    "from_radians",
    "from_two_vectors",
    "get_format",
    "hub_width",
    "interpolate",
    "inverse",
    "lerp_keyframes",
    "interpolate_spinors",
    "make_interpolator",
    "matrix_2d_from_complex",
    "matrix_from_quaternion",
    "mean",
    "mrp_from_quaternion",
    "orthogonality_defect",
    "project_to_rotation",
    "quaternion_angle",
    "quaternion_conjugate",
    "quaternion_distance",
    "quaternion_from_axis_angle",
    "quaternion_from_complex",
    "quaternion_from_components",
    "quaternion_from_euler",
    "quaternion_from_matrix",
    "quaternion_from_mrp",
    "quaternion_from_rotation_vector",
    "quaternion_mean",
    "quaternion_multiply",
    "quaternions_equal",
    "quaternions_in_frame",
    "random",
    "random_quaternions",
    "rotate_vectors",
    "rotation_vector_from_quaternion",
    "spec",
    "spinor_from_complex",
    "tilt_of_quaternion",
    "to_dimension",
    "to_radians",
    "vectors_in_frame",
    "with_axes",
    "wrap_angle",
]
