"""Without offscreen GL: a camera request fails with a message that says how to enable one; physics still runs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import numpy as np, mujoco
from gaitgap_sim.camera import CameraError, EgoCamera
model = mujoco.MjModel.from_xml_string(
    '<mujoco><worldbody><geom type="plane" size="1 1 .1"/><body pos="0 0 1"><freejoint/>'
    '<geom type="sphere" size=".1"/><camera name="ego"/></body></worldbody></mujoco>')
data = mujoco.MjData(model)
mujoco.mj_step(model, data, nstep=100)
print("physics ok", round(float(data.qpos[2]), 3))
try:
    EgoCamera(model, {"width": 64, "height": 48, "hfov_deg": 79.0},
              np.zeros((48, 64, 3), np.uint8), np.zeros((48, 64), np.float32))
except CameraError as err:
    print("camera error:", err)
else:
    print("camera created")
"""


def test_missing_gl_gives_a_how_to_and_physics_still_runs():
    env = dict(os.environ, MUJOCO_GL="disable", PYTHONPATH=str(ROOT / "python_bridge"))
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "physics ok" in out.stdout
    assert "camera error:" in out.stdout, out.stdout
    assert "MUJOCO_GL=disable" in out.stdout and "libegl1" in out.stdout and "libosmesa6" in out.stdout


def test_a_camera_the_model_lacks_is_named():
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python_bridge"))
    script = SCRIPT.replace('<camera name="ego"/>', "")
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    assert "camera error: the robot has no camera `ego`" in out.stdout, out.stdout + out.stderr
