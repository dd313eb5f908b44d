"""The scene's cameras: aimed at the arm-human pair, and rendered offscreen.

``models/scene.xml`` ships the cameras ``front``, ``side`` and ``top`` at a nominal layout;
:func:`aim_cameras` re-aims them wherever the arm and the person stand. :class:`Renderers`
keeps one :class:`mujoco.Renderer` (an OpenGL context) per image size.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from mjcost.errors import NameNotFoundError

__all__ = ["Renderers", "aim_cameras", "look_at_quat"]


def look_at_quat(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Camera quaternion looking from ``eye`` at ``target`` with world +z up (camera looks -z)."""
    f = target - eye
    f = f / np.linalg.norm(f)
    x = np.cross(f, (0.0, 0.0, 1.0))
    if np.linalg.norm(x) < 1e-6:  # looking straight down: any horizontal x axis
        x = np.array([1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    y = np.cross(-f, x)
    mat = np.stack([x, y, -f], axis=1)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, mat.ravel())
    return quat


def aim_cameras(spec: mujoco.MjSpec, base: np.ndarray, human: np.ndarray) -> None:
    """Re-aim ``front``, ``side`` and ``top`` at the arm-human pair wherever it stands.

    Args:
        spec: The room's spec (cameras it lacks are skipped).
        base: (3,) [m] the arm base; human: (3,) [m] where the person stands.
    """
    u = human[:2] - base[:2]
    dist = float(np.linalg.norm(u))
    u = u / dist if dist > 1e-6 else np.array([1.0, 0.0])
    v = np.array([-u[1], u[0]])  # to the arm's left
    mid = 0.5 * (base[:2] + human[:2])
    look_z = 1.1
    poses = {
        # behind and to the right of the arm, above it, looking at the human's front
        "front": (np.r_[base[:2] - 1.3 * u - 1.1 * v, 2.0], np.r_[human[:2] - 0.2 * u, look_z]),
        # profile of the arm-human line from the arm's right
        "side": (np.r_[mid - (2.6 + 0.5 * dist) * v, 1.5], np.r_[mid, look_z]),
        "top": (np.r_[mid - 0.01 * v, 4.2], np.r_[mid, 0.8]),
    }
    for name, (eye, target) in poses.items():
        cam = spec.camera(name)
        if cam is None:
            continue
        cam.pos = eye
        cam.quat = look_at_quat(eye, target)
        # the XML orientation is an xyaxes; the quaternion must take over
        cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT


class Renderers:
    """Offscreen renderers of one model, one per (height, width), made on first use."""

    def __init__(self, model: mujoco.MjModel, cameras: Sequence[str]) -> None:
        self.model = model
        self.cameras = tuple(cameras)
        self._by_size: dict[tuple[int, int], mujoco.Renderer] = {}

    def render(
        self,
        data: mujoco.MjData,
        camera: str,
        *,
        width: int,
        height: int,
        scene_option: mujoco.MjvOption | None = None,
    ) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of ``data`` from a named camera.

        Raises:
            NameNotFoundError: Unknown camera; the message lists the scene's cameras.
        """
        if camera not in self.cameras:
            raise NameNotFoundError("camera", camera, self.cameras, where="the scene")
        key = (int(height), int(width))
        renderer = self._by_size.get(key)
        if renderer is None:
            renderer = mujoco.Renderer(self.model, height=key[0], width=key[1])
            self._by_size[key] = renderer
        renderer.update_scene(data, camera=camera, scene_option=scene_option)
        return renderer.render().copy()

    def close(self) -> None:
        """Release the renderers' OpenGL contexts."""
        for renderer in self._by_size.values():
            renderer.close()
        self._by_size.clear()
