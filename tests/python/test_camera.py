"""The ego camera's one-pass RGB-D equals `mujoco.Renderer`'s two passes, bit for bit, in a real house with the H1."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import sys
import numpy as np, mujoco
from gaitgap_sim.camera import EgoCamera
from gaitgap_sim.scene import compile_scene, home_qpos

model = compile_scene(sys.argv[1], sys.argv[2])
data = mujoco.MjData(model)
data.qpos[:] = home_qpos(model)
# Somewhere inside the house, turned, so walls, furniture and the floor are all in view.
data.qpos[0] += -2.0
data.qpos[1] += 1.0
data.qpos[3:7] = [np.cos(0.6), 0.0, 0.0, np.sin(0.6)]
mujoco.mj_forward(model, data)
for width, height, hfov in ((224, 224, 90.0), (640, 480, 79.0)):
    rgb = np.zeros((height, width, 3), np.uint8)
    depth = np.zeros((height, width), np.float32)
    camera = EgoCamera(model, {"width": width, "height": height, "hfov_deg": hfov}, rgb, depth)
    camera.render(data)
    # The reference: mujoco.Renderer's own RGB pass and depth pass, with the camera's settings.
    reference = camera.renderer
    reference.update_scene(data, camera=camera.camera_id)
    want_rgb = reference.render().copy()
    reference.enable_depth_rendering()
    want_depth = reference.render().copy()
    reference.disable_depth_rendering()
    camera.close()
    lit = int((rgb.max(axis=2) > 0).sum())
    print(f"{width}x{height} rgb_equal={np.array_equal(rgb, want_rgb)} depth_equal={np.array_equal(depth, want_depth)} "
          f"lit={lit} depth_min={float(depth.min()):.3f} depth_median={float(np.median(depth)):.3f}")
"""


def test_one_pass_rgbd_is_bit_identical_to_the_renderers_two_passes():
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python_bridge"))
    env.setdefault("MUJOCO_GL", "egl")
    scene, robot = ROOT / "scenes/house_0/scene.xml", ROOT / "robots/h1/h1.xml"
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(scene), str(robot)], env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 2, out.stdout
    for line in lines:
        assert "rgb_equal=True" in line and "depth_equal=True" in line, line
        fields = dict(part.split("=", 1) for part in line.split()[1:])
        width, height = (int(v) for v in line.split()[0].split("x"))
        # A real picture: nearly every pixel lit, most depths at house scale (sky above the walls reads the far plane).
        assert int(fields["lit"]) > 0.9 * width * height, line
        assert 0.05 < float(fields["depth_min"]) < float(fields["depth_median"]) < 15.0, line
