"""Physical noise of one episode: apply the launch request's ``physical`` object to the model.

Thin on purpose: every value was drawn in Rust (``src/noise/physical.rs``, seeded per episode); this file only writes
it into the model, looking joints, bodies and actuators up by name. Called once from ``Sim.__init__`` in place of
``compile_scene``, so it runs before ``_make_pd_actuators``: the strength factors scale each motor's ``ctrlrange``,
which ``_make_pd_actuators`` then copies into ``actuator_forcerange``, the clip of the affine PD actuator.

Keys (all present when ``physical`` is given; see ``PhysicalParams`` in Rust for units):
``friction`` (None or sliding friction of the foot bodies' geoms and every world-body geom, bumps included),
``foot_bodies``, ``payload_kg`` and ``payload_offset_m`` (a point mass on ``base_body``: its mass and centre of mass
change, its rotational inertia is kept), ``damping_scale``, ``frictionloss_nm``, ``armature_kgm2`` (every actuated
joint), ``strength``, ``weak_joint`` (None or [joint name, factor]), ``bumps`` ([dx, dy, half side, height] boxes on
the floor, relative to the start position).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .scene import _without_empty_prefix_advisory, compile_scene, compose


def _body_id(model: mujoco.MjModel, name: str, key: str) -> int:
    body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if body_id < 0:
        raise ValueError(f"physical noise: `{key}` names body `{name}`, which is not in the model")
    return body_id


def _add_bumps(spec: mujoco.MjSpec, bumps: list, base_xy: tuple[float, float]) -> None:
    x0, y0 = base_xy
    for i, (dx, dy, half, height) in enumerate(bumps):
        spec.worldbody.add_geom(
            name=f"noise_bump_{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half, half, height / 2],
            pos=[x0 + dx, y0 + dy, height / 2],
            rgba=[0.45, 0.4, 0.35, 1.0],
        )


def apply_to_model(model: mujoco.MjModel, physical: dict) -> None:
    """Write the physical parameters into the compiled ``model`` (before the PD actuators are made)."""
    friction = physical.get("friction")
    if friction is not None:
        if not (np.isfinite(friction) and friction > 0):
            raise ValueError(f"physical noise: `friction` must be > 0, got {friction}")
        feet = {_body_id(model, name, "foot_bodies") for name in physical.get("foot_bodies", [])}
        for g in range(model.ngeom):
            if model.geom_bodyid[g] == 0 or model.geom_bodyid[g] in feet:
                model.geom_friction[g, 0] = friction

    payload = float(physical.get("payload_kg", 0.0))
    if payload > 0:
        base = _body_id(model, physical["base_body"], "base_body")
        mass = model.body_mass[base]
        offset = np.array([*physical.get("payload_offset_m", [0.0, 0.0]), 0.0])
        model.body_ipos[base] += payload / (mass + payload) * offset
        model.body_mass[base] = mass + payload

    actuated = sorted({int(model.actuator_trnid[i, 0]) for i in range(model.nu)})
    dofs = [int(model.jnt_dofadr[j]) for j in actuated]
    model.dof_damping[dofs] *= float(physical.get("damping_scale", 1.0))
    model.dof_frictionloss[dofs] += float(physical.get("frictionloss_nm", 0.0))
    model.dof_armature[dofs] += float(physical.get("armature_kgm2", 0.0))

    model.actuator_ctrlrange[:] *= float(physical.get("strength", 1.0))
    weak = physical.get("weak_joint")
    if weak is not None:
        joint, factor = weak
        joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        motors = [i for i in range(model.nu) if joint_id >= 0 and model.actuator_trnid[i, 0] == joint_id]
        if not motors:
            raise ValueError(f"physical noise: `weak_joint` names `{joint}`, which no actuator drives")
        model.actuator_ctrlrange[motors] *= float(factor)

    # Masses, armature and the like feed derived constants (subtree masses, inverse weights): recompute them.
    mujoco.mj_setConst(model, mujoco.MjData(model))


def compile_with_physical(
    scene: str | Path, robot: str | Path, physical: dict | None, base_xy_yaw: list | None = None
) -> mujoco.MjModel:
    """``compile_scene``, plus this episode's physical noise when ``physical`` is given."""
    if not physical:
        return compile_scene(scene, robot)
    spec = compose(scene, robot)
    bumps = physical.get("bumps") or []
    if bumps:
        x, y = (base_xy_yaw or [0.0, 0.0, 0.0])[:2]
        _add_bumps(spec, bumps, (float(x), float(y)))
    try:
        with _without_empty_prefix_advisory():
            model = spec.compile()
    except ValueError as err:
        raise ValueError(f"cannot compile robot {robot} in scene {scene} with physical noise: {err}") from err
    apply_to_model(model, physical)
    return model
