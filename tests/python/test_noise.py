"""Physical noise (gaitgap_sim.noise): the launch request's `physical` object changes the compiled model, by name."""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

REPO = Path(__file__).parents[2]
sys.path.insert(0, str(REPO / "python_bridge"))

from gaitgap_sim.noise import compile_with_physical  # noqa: E402
from gaitgap_sim.scene import compile_scene  # noqa: E402

SCENE = REPO / "scenes" / "flat" / "scene.xml"
H1 = REPO / "robots" / "h1" / "h1.xml"
GO2 = REPO / "robots" / "go2" / "go2.xml"


def nominal(**changes) -> dict:
    physical = {
        "friction": None,
        "foot_bodies": ["left_ankle_link", "right_ankle_link"],
        "payload_kg": 0.0,
        "payload_offset_m": [0.0, 0.0],
        "base_body": "pelvis",
        "damping_scale": 1.0,
        "frictionloss_nm": 0.0,
        "armature_kgm2": 0.0,
        "strength": 1.0,
        "weak_joint": None,
        "bumps": [],
    }
    physical.update(changes)
    return physical


def geom_body(model: mujoco.MjModel, geom: str) -> int:
    return int(model.geom_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)])


def test_no_physical_is_the_plain_model():
    a = compile_with_physical(SCENE, H1, None)
    b = compile_scene(SCENE, H1)
    assert a.ngeom == b.ngeom
    np.testing.assert_array_equal(a.geom_friction, b.geom_friction)


def test_friction_of_feet_and_floor_changes_and_nothing_else():
    base = compile_scene(SCENE, H1)
    model = compile_with_physical(SCENE, H1, nominal(friction=0.3))
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    foot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "left_foot1")
    assert model.geom_friction[floor, 0] == pytest.approx(0.3)
    assert model.geom_friction[foot, 0] == pytest.approx(0.3)
    others = [g for g in range(model.ngeom) if model.geom_bodyid[g] not in (0, geom_body(model, "left_foot1"),
                                                                             geom_body(model, "right_foot1"))]
    np.testing.assert_array_equal(model.geom_friction[others], base.geom_friction[others])


def test_payload_damping_armature_strength_and_weak_joint():
    base = compile_scene(SCENE, H1)
    physical = nominal(payload_kg=5.0, payload_offset_m=[0.1, 0.0], damping_scale=2.0, frictionloss_nm=0.5,
                       armature_kgm2=0.05, strength=0.5, weak_joint=["left_knee", 0.5])
    model = compile_with_physical(SCENE, H1, physical)
    pelvis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
    assert model.body_mass[pelvis] == pytest.approx(base.body_mass[pelvis] + 5.0)
    assert model.body_subtreemass[0] == pytest.approx(base.body_subtreemass[0] + 5.0)
    expected_shift = 5.0 / (base.body_mass[pelvis] + 5.0) * 0.1
    assert model.body_ipos[pelvis, 0] - base.body_ipos[pelvis, 0] == pytest.approx(expected_shift)
    knee = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "left_knee")
    dof = model.jnt_dofadr[knee]
    assert model.dof_damping[dof] == pytest.approx(2.0 * base.dof_damping[dof])
    assert model.dof_frictionloss[dof] == pytest.approx(base.dof_frictionloss[dof] + 0.5)
    assert model.dof_armature[dof] == pytest.approx(base.dof_armature[dof] + 0.05)
    free = model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "floating_base")]
    np.testing.assert_array_equal(model.dof_damping[free:free + 6], base.dof_damping[free:free + 6])
    for i in range(model.nu):
        factor = 0.25 if model.actuator_trnid[i, 0] == knee else 0.5
        np.testing.assert_allclose(model.actuator_ctrlrange[i], factor * base.actuator_ctrlrange[i])


def test_bumps_are_boxes_on_the_floor_around_the_start():
    model = compile_with_physical(SCENE, GO2, nominal(foot_bodies=["FR_foot"], base_body="base",
                                                      bumps=[[1.0, 0.0, 0.1, 0.02]], friction=0.4),
                                  [2.0, 3.0, 0.0])
    bump = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "noise_bump_0")
    assert bump >= 0
    np.testing.assert_allclose(model.geom_pos[bump], [3.0, 3.0, 0.01])
    np.testing.assert_allclose(model.geom_size[bump], [0.1, 0.1, 0.01])
    assert model.geom_friction[bump, 0] == pytest.approx(0.4)


@pytest.mark.parametrize("key,physical", [
    ("foot_bodies", nominal(friction=0.5, foot_bodies=["left_toe"])),
    ("weak_joint", nominal(weak_joint=["left_wrist_joint", 0.5])),
])
def test_unknown_names_are_refused_naming_the_key(key, physical):
    with pytest.raises(ValueError, match=key):
        compile_with_physical(SCENE, H1, physical)
