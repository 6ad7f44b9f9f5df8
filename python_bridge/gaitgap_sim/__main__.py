"""Entry point: `python -m gaitgap_sim <segment name> <policy process pid>` (started by the gaitgap binary)."""

import ctypes.util
import os
import sys

# Offscreen GL for the camera: EGL (Mesa's llvmpipe without a GPU), falling back to OSMesa. MuJoCo reads the
# variable when its renderer module is first imported, so it is chosen before anything imports mujoco.
if "MUJOCO_GL" not in os.environ:
    if ctypes.util.find_library("EGL"):
        os.environ["MUJOCO_GL"] = "egl"
    elif ctypes.util.find_library("OSMesa"):
        os.environ["MUJOCO_GL"] = "osmesa"

from .sim import main  # noqa: E402 - after the GL choice

if len(sys.argv) != 3 or not sys.argv[2].isdigit():
    print("usage: python -m gaitgap_sim SEGMENT_NAME PARENT_PID (started by `gaitgap`, not by hand)", file=sys.stderr)
    sys.exit(64)
sys.exit(main(sys.argv[1], int(sys.argv[2])))
