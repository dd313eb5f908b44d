"""The Azure Kinect Body Tracking SDK's skeleton and its mapping to the project's Kinect v2 joints.

The Body Tracking SDK (``k4abt``) tracks 32 joints per body in the order of its enum
``k4abt_joint_id_t`` (:data:`K4ABT_JOINTS`). The Azure Kinect ROS driver publishes them on the
topic ``body_tracking_data`` as a ``visualization_msgs/msg/MarkerArray`` with one ``SPHERE``
marker per joint, ``marker.id = body_id * 100 + joint index`` (:data:`ID_STRIDE`), positions
in metres in the frame ``depth_camera_link`` (:data:`DEPTH_FRAME`). The reader and writer of such
bags are in :mod:`irl.data.rosbag_format`; this module only holds the names (it imports nothing).

:data:`ROSBAG_PRESETS` maps the 32 joints to the 25 Kinect v2 joints the pipeline uses, like the
C3D and BVH presets of :mod:`irl.data.formats`: a Kinect joint is the mean of the listed k4abt
joints. Every Kinect v2 joint has a k4abt joint of the same name except ``SpineShoulder`` (the
base of the neck between the shoulders), which is the mean of the two clavicle joints; k4abt's
``SPINE_CHEST``, ``NOSE``, eyes and ears have no Kinect v2 counterpart and are not used.
"""

from __future__ import annotations

__all__ = [
    "DEFAULT_TOPIC",
    "DEPTH_FRAME",
    "ID_STRIDE",
    "K4ABT_JOINTS",
    "ROSBAG_PRESETS",
    "k4abt_index",
]

#: ``k4abt_joint_id_t`` in enum order (index = the SDK's joint id).
K4ABT_JOINTS: tuple[str, ...] = (
    "PELVIS",
    "SPINE_NAVEL",
    "SPINE_CHEST",
    "NECK",
    "CLAVICLE_LEFT",
    "SHOULDER_LEFT",
    "ELBOW_LEFT",
    "WRIST_LEFT",
    "HAND_LEFT",
    "HANDTIP_LEFT",
    "THUMB_LEFT",
    "CLAVICLE_RIGHT",
    "SHOULDER_RIGHT",
    "ELBOW_RIGHT",
    "WRIST_RIGHT",
    "HAND_RIGHT",
    "HANDTIP_RIGHT",
    "THUMB_RIGHT",
    "HIP_LEFT",
    "KNEE_LEFT",
    "ANKLE_LEFT",
    "FOOT_LEFT",
    "HIP_RIGHT",
    "KNEE_RIGHT",
    "ANKLE_RIGHT",
    "FOOT_RIGHT",
    "HEAD",
    "NOSE",
    "EYE_LEFT",
    "EAR_LEFT",
    "EYE_RIGHT",
    "EAR_RIGHT",
)
#: The driver's marker id: ``body_id * ID_STRIDE + joint index``.
ID_STRIDE = 100
#: The driver's body tracking topic (relative; ``/body_tracking_data`` without a namespace).
DEFAULT_TOPIC = "/body_tracking_data"
#: The frame the driver stamps its body markers with (after an optional ``tf_prefix``).
DEPTH_FRAME = "depth_camera_link"


def _azure_kinect() -> dict[str, tuple[str, ...]]:
    out: dict[str, tuple[str, ...]] = {
        "SpineBase": ("PELVIS",),
        "SpineMid": ("SPINE_NAVEL",),
        "SpineShoulder": ("CLAVICLE_LEFT", "CLAVICLE_RIGHT"),
        "Neck": ("NECK",),
        "Head": ("HEAD",),
    }
    for side in ("Left", "Right"):
        s = side.upper()
        for kinect, k4abt in (
            ("Shoulder", "SHOULDER"),
            ("Elbow", "ELBOW"),
            ("Wrist", "WRIST"),
            ("Hand", "HAND"),
            ("HandTip", "HANDTIP"),
            ("Thumb", "THUMB"),
            ("Hip", "HIP"),
            ("Knee", "KNEE"),
            ("Ankle", "ANKLE"),
            ("Foot", "FOOT"),
        ):
            out[f"{kinect}{side}"] = (f"{k4abt}_{s}",)
    return out


#: Body tracking presets: Kinect v2 joint -> the k4abt joints whose mean is that joint.
ROSBAG_PRESETS: dict[str, dict[str, tuple[str, ...]]] = {"azure-kinect": _azure_kinect()}


def k4abt_index(name: str | int) -> int:
    """The joint index of a k4abt joint name (any case, with or without ``K4ABT_JOINT_``) or
    index (``15``, ``"15"``).

    Raises:
        ValueError: Unknown name or index out of range; the message lists the valid names.
    """
    text = str(name).strip()
    if text.lstrip("-").isdigit():
        i = int(text)
        if 0 <= i < len(K4ABT_JOINTS):
            return i
        raise ValueError(f"k4abt joint index {i} is out of range 0..{len(K4ABT_JOINTS) - 1}")
    key = text.upper().removeprefix("K4ABT_JOINT_").replace("-", "_")
    if key not in K4ABT_JOINTS:
        raise ValueError(
            f"unknown k4abt joint {name!r}; valid choices: {', '.join(K4ABT_JOINTS)} (or 0..31)"
        )
    return K4ABT_JOINTS.index(key)
