"""The egocentric camera: MuJoCo's offscreen renderer writing RGB and metric depth straight into the segment.

Rendered only when a command carries the RENDER flag (a logged frame or a policy step), never every physics step.
Cheap settings by default: shadows, reflections, skybox and multisampling off (about 5 ms instead of 35 ms a frame
with Mesa's software renderer; docs/logging.md, "Camera").

One frame is one render: colour and depth are read from the same pass. `mujoco.Renderer` renders twice for RGB-D
(its depth mode redraws with segmentation colours); with reflections and the skybox off the two passes write the same
depth buffer, so one pass gives bit-identical depth at about 60 % of the time (tests/python/test_camera.py).
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np

HOW_TO_ENABLE_GL = (
    "offscreen rendering needs EGL or OSMesa: install Debian's `libegl1 libegl-mesa0 libgl1-mesa-dri` (EGL, the "
    "default) or `libosmesa6` and set MUJOCO_GL=osmesa; runs that log no camera frames need neither"
)


class CameraError(RuntimeError):
    """The camera cannot be set up; the message says why and how to fix it."""


def gl_backend() -> str:
    """The OpenGL backend MuJoCo will use (the `MUJOCO_GL` the sim was started with)."""
    return os.environ.get("MUJOCO_GL", "")


def _reverse_z_coefficients(model: mujoco.MjModel) -> tuple[float, float]:
    """(c, d) with metres = d / (buffer + c) for MuJoCo's reversed-Z perspective depth buffer.

    The same float32 arithmetic as `mujoco.Renderer`'s depth mode (which mirrors glFrustum), so depth is bit-identical.
    """
    extent = model.stat.extent
    zfar = np.float32(model.vis.map.zfar * extent)
    znear = np.float32(model.vis.map.znear * extent)
    c = -(zfar + znear) / (zfar - znear)
    d = -(np.float32(2) * zfar * znear) / (zfar - znear)
    return np.float32(-0.5) * c - np.float32(0.5), np.float32(-0.5) * d


class EgoCamera:
    """One named model camera rendered at a fixed resolution into caller-owned arrays."""

    def __init__(self, model: mujoco.MjModel, request: dict, rgb_out: np.ndarray, depth_out: np.ndarray):
        name = request.get("name", "ego")
        self.camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
        if self.camera_id < 0:
            cameras = [model.camera(i).name for i in range(model.ncam)]
            raise CameraError(f"the robot has no camera `{name}` (cameras in the model: {cameras or 'none'})")
        width, height = int(request["width"]), int(request["height"])
        if rgb_out.shape != (height, width, 3) or depth_out.shape != (height, width):
            raise CameraError(
                f"camera {width}x{height} does not match the segment's image regions {rgb_out.shape[1]}x{rgb_out.shape[0]}"
            )
        # MuJoCo cameras have square pixels and a vertical field of view; the request gives the horizontal one.
        hfov = math.radians(float(request["hfov_deg"]))
        model.cam_fovy[self.camera_id] = math.degrees(2.0 * math.atan(math.tan(hfov / 2.0) * height / width))
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
        cheap = bool(request.get("cheap", True))
        if cheap:
            model.vis.quality.offsamples = 0
        try:
            self.renderer = mujoco.Renderer(model, height, width)
        except Exception as err:  # noqa: BLE001 - any GL failure gets the same how-to
            backend = gl_backend() or "unset"
            raise CameraError(f"cannot create an offscreen renderer (MUJOCO_GL={backend}): {err}; {HOW_TO_ENABLE_GL}") from None
        if cheap:
            flags = self.renderer.scene.flags
            flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        self.rgb_out = rgb_out
        self.depth_out = depth_out
        self._rgb_gl = np.empty_like(rgb_out)
        self._depth_gl = np.empty(depth_out.shape, dtype=np.float32)
        self._depth_c, self._depth_d = _reverse_z_coefficients(model)

    def render(self, data: mujoco.MjData) -> None:
        """RGB and metric depth [m] of the current kinematics from one pass (call after mj_step1 / mj_forward)."""
        renderer = self.renderer
        renderer.update_scene(data, camera=self.camera_id)
        # The renderer's own context, scene and viewport: the documented way to read colour and depth at once.
        context, viewport = renderer._mjr_context, renderer._rect  # noqa: SLF001
        mujoco.mjr_render(viewport, renderer._scene, context)  # noqa: SLF001
        mujoco.mjr_readPixels(self._rgb_gl, self._depth_gl, viewport, context)
        # OpenGL rows run bottom-up.
        np.copyto(self.rgb_out, self._rgb_gl[::-1])
        self.depth_out[:] = (self._depth_d / (self._depth_gl[::-1].astype(np.float64) + self._depth_c)).astype(np.float32)

    def close(self) -> None:
        self.renderer.close()


def camera_handshake(model: mujoco.MjModel) -> list[dict]:
    """Every model camera: its body and pose in that body, so the policy process can place it in the world."""
    cameras = []
    for i in range(model.ncam):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.cam_bodyid[i])) or ""
        cameras.append({
            "name": model.camera(i).name,
            "body": body,
            "pos": [float(v) for v in model.cam_pos[i]],
            "quat": [float(v) for v in model.cam_quat[i]],
            "fovy_deg": float(model.cam_fovy[i]),
        })
    return cameras
