"""Ecosystem presets: each tool's frame and storage conventions, as rows of data.

A :class:`Preset` names a coordinate frame (``axes``, see ``core._frames``)
and the conventions the tool stores rotations in: quaternion ``order``, its
Euler ``sequence``, ``frame`` (intrinsic or extrinsic), ``signs`` and
``unit``. ``"preset": "unity"`` on a rotation or target fills in, of these,
the conventions its format has; conventions given explicitly override the
preset. Each row cites the sources it was checked against; ``notes`` says
where a tool's documentation is ambiguous and which reading is taken.

Euler angles are listed in the order the tool applies them (``sequence[0]``
first), which is not always the order the tool stores them in: Unity's
``eulerAngles`` is the vector (x, y, z) but applies z, then x, then y, so
its Euler angles here are ``[z, x, y]``; Unreal's ``FRotator(Pitch, Yaw,
Roll)`` applies roll, then pitch, then yaw, so here it is ``[roll, pitch,
yaw]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Preset:
    """One ecosystem's frame and storage conventions.

    ``conventions`` maps a convention name (``axes``, ``order``,
    ``sequence``, ``frame``, ``signs``, ``unit``) to its value; a format takes
    those it has. ``sources`` are the documents and code it was checked
    against; ``notes`` says what they leave ambiguous.
    """

    name: str
    description: str
    conventions: Mapping[str, str]
    sources: tuple[str, ...]
    notes: str = ""

    @property
    def axes(self) -> str:
        return self.conventions["axes"]


PRESETS: dict[str, Preset] = {
    p.name: p
    for p in [
        Preset(
            "ros",
            "ROS (REP 103): body frame x forward, y left, z up; geometry_msgs/Quaternion (x, y, z, w); roll, pitch, "
            "yaw about the fixed axes X, Y, Z, in radians.",
            {"axes": "FLU", "order": "xyzw", "sequence": "XYZ", "frame": "extrinsic", "unit": "rad"},
            (
                "https://www.ros.org/reps/rep-0103.html",
                "https://docs.ros.org/en/noetic/api/geometry_msgs/html/msg/Quaternion.html",
                "https://github.com/ros2/geometry2/blob/rolling/tf2/include/tf2/LinearMath/Quaternion.hpp",
            ),
            "REP 103's world frames are ENU (x east); this preset is its body frame. tf2's setRPY is about fixed "
            "axes: roll about X first, then pitch about Y, then yaw about Z.",
        ),
        Preset(
            "ros_optical",
            "ROS camera optical frames (REP 103, suffix _optical): x right, y down, z forward; otherwise as `ros`.",
            {"axes": "RDF", "order": "xyzw", "sequence": "XYZ", "frame": "extrinsic", "unit": "rad"},
            ("https://www.ros.org/reps/rep-0103.html",),
        ),
        Preset(
            "unity",
            "Unity: x right, y up, z forward (left-handed); Quaternion (x, y, z, w); Euler angles applied z, then x, "
            "then y about the fixed axes, in degrees (angles [z, x, y] of eulerAngles (x, y, z)).",
            {"axes": "RUF", "order": "xyzw", "sequence": "ZXY", "frame": "extrinsic", "unit": "deg"},
            (
                "https://docs.unity3d.com/ScriptReference/Transform-eulerAngles.html",
                "https://docs.unity3d.com/ScriptReference/Quaternion.html",
                "https://github.com/Unity-Technologies/ROS-TCP-Connector/blob/main/com.unity.robotics.ros-tcp-connector/"
                "Runtime/ROSGeometry/CoordinateSpaces.cs",
            ),
            "Unity's docs say both 'z, then x, then y' (Transform.eulerAngles) and, in Unity.Mathematics, that angles "
            "are 'clockwise when looking along the rotation axis towards the origin': in its left-handed frame that "
            "is the ordinary formula on coordinates, the left-hand rule seen from the axis's tip.",
        ),
        Preset(
            "unreal",
            "Unreal Engine: x forward, y right, z up (left-handed); FQuat (X, Y, Z, W); FRotator applied roll, then "
            "pitch, then yaw about the fixed axes, in degrees, with positive pitch nose up and positive roll "
            "clockwise seen from behind: angles [roll, pitch, yaw] with signs --+.",
            {
                "axes": "FRU",
                "order": "xyzw",
                "sequence": "XYZ",
                "frame": "extrinsic",
                "signs": "--+",
                "unit": "deg",
            },
            (
                "https://dev.epicgames.com/documentation/en-us/unreal-engine/API/Runtime/Core/Math/FRotator",
                "https://dev.epicgames.com/documentation/en-us/unreal-engine/coordinate-system-and-spaces-in-unreal-engine",
            ),
            "The signs follow FRotationTranslationMatrix (Engine/Source/Runtime/Core/Public/Math/"
            "RotationTranslationMatrix.h): its first row, the rotated x axis, is (cos P cos Y, cos P sin Y, sin P). "
            "Epic's repository needs an account, so that file was read in public copies; the test reproduces its "
            "matrix. FRotator's constructor takes (Pitch, Yaw, Roll): reorder to [roll, pitch, yaw].",
        ),
        Preset(
            "threejs",
            "three.js: x right, y up, z toward the viewer (the camera looks down -z); Quaternion (x, y, z, w); Euler "
            "order 'XYZ' (the default): the matrix is Rx Ry Rz, intrinsic XYZ, in radians.",
            {"axes": "RUB", "order": "xyzw", "sequence": "XYZ", "frame": "intrinsic", "unit": "rad"},
            (
                "https://threejs.org/docs/#api/en/math/Euler",
                "https://github.com/mrdoob/three.js/blob/dev/src/math/Quaternion.js",
                "https://threejs.org/manual/#en/fundamentals",
            ),
            "three.js's Euler docs say 'XYZ' rotates about X, then Y, then Z, without saying about which axes; "
            "Quaternion.setFromEuler computes qx qy qz, which is intrinsic XYZ (extrinsic ZYX).",
        ),
        Preset(
            "blender",
            "Blender: x right, y forward (away from the viewer of the Front view), z up; mathutils.Quaternion "
            "(w, x, y, z); Euler mode 'XYZ' (the default): X, then Y, then Z about the fixed axes, in radians.",
            {"axes": "RFU", "order": "wxyz", "sequence": "XYZ", "frame": "extrinsic", "unit": "rad"},
            (
                "https://docs.blender.org/api/current/mathutils.html",
                "https://docs.blender.org/manual/en/latest/editors/3dview/navigate/viewpoint.html",
                "https://github.com/blender/blender/blob/main/source/blender/blenlib/intern/math_rotation.cc",
            ),
            "Blender names no forward axis: its Front view looks along +y, so +y is forward here; a model's front "
            "conventionally faces -y (toward that viewer), in which case the model's own frame is LBU. The Python "
            "API takes radians; the user interface shows degrees.",
        ),
        Preset(
            "opencv",
            "OpenCV camera frame: x right, y down, z forward; cv::Quat (w, x, y, z); radians. OpenCV has no default "
            "Euler sequence (cv::Quat::toEulerAngles takes one), so Euler targets name their own.",
            {"axes": "RDF", "order": "wxyz", "unit": "rad"},
            (
                "https://docs.opencv.org/4.x/d9/d0c/group__calib3d.html",
                "https://docs.opencv.org/4.x/df/d57/classcv_1_1Quat.html",
            ),
        ),
        Preset(
            "ned",
            "Aerospace north-east-down (x north, y east, z down; a vehicle's FRD body frame at zero yaw); quaternions "
            "(w, x, y, z) as MAVLink and PX4 store them; yaw, pitch, roll (intrinsic ZYX), in radians.",
            {"axes": "NED", "order": "wxyz", "sequence": "ZYX", "frame": "intrinsic", "unit": "rad"},
            (
                "https://mavlink.io/en/messages/common.html#ATTITUDE_QUATERNION",
                "https://docs.px4.io/main/en/ros/external_position_estimation.html",
            ),
            "An attitude that maps an FRD body to NED, changed to a FLU body in ENU (mavros), changes two frames, "
            "one on each side: that is C_world R C_body^T, not this preset's change of one frame.",
        ),
        Preset(
            "enu",
            "Geodesy and ROS world frames, east-north-up (x east, y north, z up); quaternions (w, x, y, z); yaw, "
            "pitch, roll (intrinsic ZYX), in radians.",
            {"axes": "ENU", "order": "wxyz", "sequence": "ZYX", "frame": "intrinsic", "unit": "rad"},
            (
                "https://www.ros.org/reps/rep-0103.html",
                "https://github.com/mavlink/mavros/blob/master/mavros/src/lib/ftf_frame_conversions.cpp",
            ),
            "ENU is right-handed with yaw counter-clockwise from east; NED's yaw is clockwise from north.",
        ),
    ]
}


__all__ = ["PRESETS", "Preset"]
