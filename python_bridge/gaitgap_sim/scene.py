"""Put a robot into a scene with MuJoCo's model-editing API (MjSpec attach).

Scenes (``scenes/<name>/scene.xml``) hold the world only: floor, obstacles, lights, textures. Robots
(``robots/<name>/<name>.xml``) hold everything about the robot, including its physics options. ``compose`` loads both
files and attaches the robot's world body into the scene's world at the origin. No ``<include>`` is involved, so each
file resolves its own relative paths, and neither has to know where the other lives.

Precedence when the two are combined:

- ``<option>`` (timestep, integrator, solver, iterations, cone, impratio, gravity, flags, ...): the robot's, every field,
  including those the robot file leaves at MuJoCo's defaults. They are copied into the scene before the attach, so
  MuJoCo sees no conflict. A scene that writes ``<option>`` at all is rejected with ``ValueError``: physics options
  belong to the robot file.
- ``<visual>``, ``<statistic>``, ``<size>``, lights, floor, world assets: the scene's. MuJoCo 4.0.1 drops a robot's
  ``<visual>`` and ``<statistic>`` silently (but warns for ``znear``, ``zfar``, ``realtime``) and a robot's ``<size>``
  with a warning, so robot files should not write them.
- ``<compiler>`` (angle units, autolimits, ...): each file's own settings apply to its own elements (MuJoCo keeps
  compiler settings per element through the attach).
- default classes, keyframes, sensors, actuators, contact excludes, sites, cameras: the robot's, carried over by the
  attach under their own names (empty prefix). MuJoCo 4.0.1 merges the robot's keyframes into the combined model and
  completes them for joints of the scene (say, a free-floating obstacle) with those joints' ``qpos0``.

MuJoCo 4.0.1 warns on every compilation of a spec that had something attached with an empty prefix ("Attaching a spec
with an empty prefix may prevent the model from being saved correctly"). The warning is about writing the combined spec
back to XML (``MjSpec.to_xml``) when default-class names of the two files collide; the compiled model is not affected.
The prefix has to stay empty because the joint, actuator, site and sensor names are the contract with the policy
process. MuJoCo logs the message when attaching and raises it as a Python warning when compiling: ``compose`` and
``compile_scene`` silence exactly that message and let every other warning through. Compiling the spec from
``compose`` yourself shows it again.
"""

from __future__ import annotations

import contextlib
import re
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

__all__ = ["compose", "compile_scene", "home_qpos", "ROOT_JOINT", "HOME_KEY"]

ROOT_JOINT = "floating_base"
"""Name of the free joint of every robot's root body."""

HOME_KEY = "home"
"""Name of every robot's standing keyframe."""

EMPTY_PREFIX_WARNING = "Attaching a spec with an empty prefix may prevent the model from being saved correctly."

_OPTION_FIELDS = tuple(name for name in dir(mujoco.MjSpec().option) if not name.startswith("_"))


def _load_spec(path: str | Path, role: str) -> mujoco.MjSpec:
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"{role} file not found: {file}")
    try:
        return mujoco.MjSpec.from_file(str(file.resolve()))
    except Exception as err:  # MuJoCo reports parse errors as ValueError; keep any other kind readable too
        raise ValueError(f"invalid {role} file {file}: {err}") from err


def _scene_authors_options(scene: mujoco.MjSpec) -> bool:
    authored = scene.authored
    return bool(authored.option or authored.enableflags or authored.disableflags or authored.disableactuator)


@contextlib.contextmanager
def _without_empty_prefix_advisory() -> Iterator[None]:
    previous = mujoco.get_mju_user_warning()

    def forward(message: str) -> None:
        if message.startswith(EMPTY_PREFIX_WARNING):
            return
        if previous is not None:
            previous(message)
        else:
            print(f"WARNING: {message}", file=sys.stderr)

    mujoco.set_mju_user_warning(forward)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=re.escape(EMPTY_PREFIX_WARNING))
            yield
    finally:
        mujoco.set_mju_user_warning(previous)


def compose(scene_path: str | Path, robot_path: str | Path) -> mujoco.MjSpec:
    """Return the scene's spec with the robot attached at the world origin, with the robot's physics options.

    Raises ValueError naming the file when either file is missing or invalid, when the scene sets ``<option>``, or
    when the robot has no free joint ``floating_base``.
    """
    scene = _load_spec(scene_path, "scene")
    robot = _load_spec(robot_path, "robot")
    if _scene_authors_options(scene):
        raise ValueError(
            f"scene file {scene_path} sets <option>; physics options belong to the robot file ({robot_path})"
        )
    root_joint = robot.joint(ROOT_JOINT)
    if root_joint is None or root_joint.type != mujoco.mjtJoint.mjJNT_FREE:
        raise ValueError(f"robot file {robot_path} has no free joint named '{ROOT_JOINT}'")

    for name in _OPTION_FIELDS:
        value = getattr(robot.option, name)
        setattr(scene.option, name, value.copy() if isinstance(value, np.ndarray) else value)

    with _without_empty_prefix_advisory():
        scene.attach(robot, frame=scene.worldbody.add_frame(), prefix="")
    return scene


def compile_scene(scene_path: str | Path, robot_path: str | Path) -> mujoco.MjModel:
    """Compose ``scene_path`` and ``robot_path`` (see ``compose``) and compile the result.

    Raises ValueError naming both files when MuJoCo refuses the combination (for example a name used by both).
    """
    spec = compose(scene_path, robot_path)
    try:
        with _without_empty_prefix_advisory():
            return spec.compile()
    except ValueError as err:
        raise ValueError(f"cannot compile robot {robot_path} in scene {scene_path}: {err}") from err


def home_qpos(model: mujoco.MjModel) -> np.ndarray:
    """Return a copy of the qpos of the ``home`` keyframe (length ``model.nq``)."""
    key_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    if key_id < 0:
        raise ValueError(f"model has no keyframe named '{HOME_KEY}'")
    return model.key_qpos[key_id].copy()
