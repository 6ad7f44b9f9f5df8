"""Report the compiled geometry of a scene, for the navigation grid (`gaitgap::nav`).

    python -m gaitgap_sim.describe SCENE.xml

Compiles the scene alone (no robot) with ``mujoco.MjModel.from_xml_path``, runs ``mj_forward`` so every geom has its
world pose, and prints one JSON object on stdout:

- ``scene``: the path as given; ``mujoco_version``;
- ``stat``: ``{"extent": [m], "center": [x, y, z] [m]}`` (the model's ``<statistic>``, or MuJoCo's computed values);
- ``geoms``: for every geom, in model order: ``name`` (``""`` when unnamed), ``type`` (``plane``, ``hfield``, ``sphere``,
  ``capsule``, ``ellipsoid``, ``cylinder``, ``box``, ``mesh``, ``sdf``), ``size`` (MuJoCo's 3 ``geom_size`` values [m]),
  ``pos`` (world, [m]), ``mat`` (world-from-geom rotation, 9 values, row-major), ``body`` (name), ``body_static``
  (``body_weldid == 0``: no joint between the body and the world), ``body_mocap`` (a mocap body: welded, but moved by
  the user), ``contype``, ``conaffinity``, ``group``; and for ``mesh`` geoms ``aabb``: ``{"min": [3], "max": [3]}``, the
  world-space bounding box of the mesh vertices (for ``hfield`` and ``sdf`` geoms, the world box around MuJoCo's
  geom-frame ``geom_aabb``).

It only reports what MuJoCo compiled: deciding what blocks a robot is the Rust side's job. A missing file or a scene
MuJoCo refuses prints a message naming the file on stderr and exits with code 2 (64 for a wrong command line).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mujoco
import numpy as np

__all__ = ["describe", "main"]

GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_HFIELD): "hfield",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
    int(mujoco.mjtGeom.mjGEOM_SDF): "sdf",
}


def _floats(values: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).ravel()]


def _box(lo: np.ndarray, hi: np.ndarray) -> dict[str, list[float]]:
    return {"min": _floats(lo), "max": _floats(hi)}


def _world_aabb(model: mujoco.MjModel, data: mujoco.MjData, geom_id: int) -> dict[str, list[float]] | None:
    pos = data.geom_xpos[geom_id]
    mat = data.geom_xmat[geom_id].reshape(3, 3)
    kind = int(model.geom_type[geom_id])
    if kind == int(mujoco.mjtGeom.mjGEOM_MESH):
        mesh_id = int(model.geom_dataid[geom_id])
        start, count = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
        # Compiled mesh vertices are in the geom frame (the compiler folds the mesh's offset into the geom pose).
        world = model.mesh_vert[start : start + count].astype(float) @ mat.T + pos
        return _box(world.min(axis=0), world.max(axis=0))
    if kind in (int(mujoco.mjtGeom.mjGEOM_HFIELD), int(mujoco.mjtGeom.mjGEOM_SDF)):
        center, half = model.geom_aabb[geom_id, :3], model.geom_aabb[geom_id, 3:]
        world_center, world_half = pos + mat @ center, np.abs(mat) @ half
        return _box(world_center - world_half, world_center + world_half)
    return None


def describe(scene: Path) -> dict:
    """The compiled geometry of `scene` (see the module docs). Raises whatever MuJoCo raises for a bad scene."""
    model = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geoms = []
    for geom_id in range(model.ngeom):
        body_id = int(model.geom_bodyid[geom_id])
        entry = {
            "name": model.geom(geom_id).name,
            "type": GEOM_TYPES.get(int(model.geom_type[geom_id]), f"unknown({int(model.geom_type[geom_id])})"),
            "size": _floats(model.geom_size[geom_id]),
            "pos": _floats(data.geom_xpos[geom_id]),
            "mat": _floats(data.geom_xmat[geom_id]),
            "body": model.body(body_id).name,
            "body_static": bool(model.body_weldid[body_id] == 0),
            "body_mocap": bool(model.body_mocapid[body_id] >= 0),
            "contype": int(model.geom_contype[geom_id]),
            "conaffinity": int(model.geom_conaffinity[geom_id]),
            "group": int(model.geom_group[geom_id]),
        }
        aabb = _world_aabb(model, data, geom_id)
        if aabb is not None:
            entry["aabb"] = aabb
        geoms.append(entry)
    return {
        "scene": str(scene),
        "mujoco_version": mujoco.__version__,
        "stat": {"extent": float(model.stat.extent), "center": _floats(model.stat.center)},
        "geoms": geoms,
    }


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m gaitgap_sim.describe SCENE.xml", file=sys.stderr)
        return 64
    scene = Path(argv[1])
    if not scene.is_file():
        print(f"gaitgap_sim.describe: scene file not found: {scene}", file=sys.stderr)
        return 2
    try:
        report = describe(scene)
    except Exception as error:  # noqa: BLE001 - MuJoCo raises ValueError for every compile error; report any
        print(f"gaitgap_sim.describe: cannot compile {scene}: {error}", file=sys.stderr)
        return 2
    json.dump(report, sys.stdout, separators=(",", ":"))
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
