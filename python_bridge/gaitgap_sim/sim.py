"""The sim process: load scene + robot, publish the handshake, then step physics in lockstep.

Thin on purpose: this file steps MuJoCo, applies physical requests (reset, base pose, push, friction),
and publishes what MuJoCo computed. It holds no control logic. The per-joint LowCmd law
`tau = tau_ff + kp (q* - q) + kd (dq* - dq)` is evaluated by MuJoCo itself on every physics step: each
torque motor becomes an affine actuator (gain 1, bias -kp q - kd dq, force clipped to the motor's
ctrlrange), and `Segment.exchange` writes `ctrl = tau_ff + kp q* + kd dq*` and the bias gains.

The per-tick scalars cross the bridge by name: the sim fills a `bridge.StateHeader` (`state.time`,
`state.ncon`, ...) and `exchange` returns a `bridge.CommandHeader` (`command.decimation`, `command.flags`, ...).

Tick order: `mj_step1` (positions, velocities, sensors of the current state) -> publish -> wait for the
command -> apply requests -> `mj_step2` -> `mj_step` x (decimation - 1). The published state is therefore
exactly the state the command answers. Acceleration-stage sensors (touch, accelerometer) come from the
previous physics step (one step, 2 ms, old).
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import mujoco
import numpy as np

import gaitgap_bridge as bridge

from .camera import CameraError, EgoCamera, camera_handshake
from .noise import compile_with_physical
from .scene import home_qpos

# Cumulative warning counts are cheap to publish but not free (about 1 us); refresh them every N ticks.
WARNING_REFRESH_TICKS = 32
NEVER = 2**64 - 1


class LaunchError(ValueError):
    """The launch request or the model is unusable; the message says why and how to fix it."""


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def _check_fits(model: mujoco.MjModel, capacity: dict, njac: int) -> None:
    sizes = {
        "max_nq": model.nq,
        "max_nv": model.nv,
        "max_nu": model.nu,
        "max_nbody": model.nbody,
        "max_nsensordata": model.nsensordata,
        "max_jacobian_bodies": njac,
    }
    for key, size in sizes.items():
        if size > capacity[key]:
            raise LaunchError(f"the model needs {key[4:]} = {size} but the segment's capacity is {capacity[key]}")


def _make_pd_actuators(model: mujoco.MjModel) -> None:
    """Turn every torque motor into an affine actuator that evaluates the LowCmd PD law each step."""
    for i in range(model.nu):
        name = model.actuator(i).name
        if model.actuator_trntype[i] != mujoco.mjtTrn.mjTRN_JOINT:
            raise LaunchError(f"actuator `{name}` does not drive a joint; gaitgap drives joint torque motors only")
        if model.actuator_gear[i, 0] != 1.0:
            raise LaunchError(f"actuator `{name}` has gear {model.actuator_gear[i, 0]}; gaitgap expects gear 1")
        if model.actuator_biastype[i] != mujoco.mjtBias.mjBIAS_NONE or not model.actuator_ctrllimited[i]:
            raise LaunchError(
                f"actuator `{name}` is not a torque motor with a ctrlrange; declare <motor ctrlrange=...> "
                "with the joint's torque limits"
            )
    model.actuator_forcerange[:] = model.actuator_ctrlrange
    model.actuator_forcelimited[:] = 1
    model.actuator_ctrllimited[:] = 0
    model.actuator_gaintype[:] = mujoco.mjtGain.mjGAIN_FIXED
    model.actuator_gainprm[:, 0] = 1.0
    model.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_AFFINE
    model.actuator_biasprm[:, :3] = 0.0


def _enum_name(enum_type, value: int, prefix: str) -> str:
    return enum_type(int(value)).name.removeprefix(prefix).lower()


def handshake(model: mujoco.MjModel, jacobian_bodies: list[int]) -> dict:
    """Names and addresses of everything the policy process may look up, from the compiled model."""

    def name_of(obj_type, idx: int) -> str:
        return mujoco.mj_id2name(model, obj_type, int(idx)) or ""

    joints = [
        {
            "name": model.joint(i).name,
            "type": _enum_name(mujoco.mjtJoint, model.jnt_type[i], "mjJNT_"),
            "qpos_adr": int(model.jnt_qposadr[i]),
            "dof_adr": int(model.jnt_dofadr[i]),
            "body": name_of(mujoco.mjtObj.mjOBJ_BODY, model.jnt_bodyid[i]),
            "limited": bool(model.jnt_limited[i]),
            "range": [float(v) for v in model.jnt_range[i]],
        }
        for i in range(model.njnt)
    ]
    actuators = [
        {
            "name": model.actuator(i).name,
            "id": i,
            "joint": name_of(mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[i, 0]),
            "force_range": [float(v) for v in model.actuator_forcerange[i]],
        }
        for i in range(model.nu)
    ]
    bodies = [
        {
            "name": model.body(i).name,
            "id": i,
            "parent": int(model.body_parentid[i]),
            "mass": float(model.body_mass[i]),
        }
        for i in range(model.nbody)
    ]
    sites = [
        {"name": model.site(i).name, "id": i, "body": name_of(mujoco.mjtObj.mjOBJ_BODY, model.site_bodyid[i])}
        for i in range(model.nsite)
    ]
    sensors = [
        {
            "name": model.sensor(i).name,
            "type": _enum_name(mujoco.mjtSensor, model.sensor_type[i], "mjSENS_"),
            "adr": int(model.sensor_adr[i]),
            "dim": int(model.sensor_dim[i]),
        }
        for i in range(model.nsensor)
    ]
    keyframes = [{"name": model.key(i).name, "qpos": [float(v) for v in model.key_qpos[i]]} for i in range(model.nkey)]
    return {
        "mujoco_version": mujoco.__version__,
        "timestep": float(model.opt.timestep),
        "gravity": [float(v) for v in model.opt.gravity],
        "nq": model.nq,
        "nv": model.nv,
        "nu": model.nu,
        "nbody": model.nbody,
        "nsensordata": model.nsensordata,
        "total_mass": float(model.body_subtreemass[0]),
        "joints": joints,
        "actuators": actuators,
        "bodies": bodies,
        "sites": sites,
        "sensors": sensors,
        "keyframes": keyframes,
        "jacobian_bodies": jacobian_bodies,
        "cameras": camera_handshake(model),
    }


class Sim:
    """One loaded model, stepping in lockstep with the policy process through `segment`."""

    def __init__(self, segment: "bridge.Segment", launch: dict):
        self.segment = segment
        if launch.get("cpu") is not None:
            os.sched_setaffinity(0, {int(launch["cpu"])})
        try:
            scene = Path(launch["scene"])
            robot = Path(launch["robot"])
        except KeyError as missing:
            raise LaunchError(f"launch request lacks {missing}") from None
        self.model = compile_with_physical(scene, robot, launch.get("physical"), launch.get("base_xy_yaw"))
        if launch.get("timestep"):
            self.model.opt.timestep = float(launch["timestep"])
        # MuJoCo would reset a diverged state to qpos0 at time 0 and go on; publish it instead, so the policy
        # process sees the NaN or huge values and ends the episode as `sim_diverged`.
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data = mujoco.MjData(self.model)
        names = launch.get("jacobian_bodies", [])
        self.jacobian_bodies = []
        for name in names:
            body_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
            if body_id < 0:
                raise LaunchError(f"jacobian body `{name}` is not in the model {robot}")
            self.jacobian_bodies.append(body_id)
        _check_fits(self.model, segment.capacity(), len(self.jacobian_bodies))
        _make_pd_actuators(self.model)
        self.home = home_qpos(self.model)
        self.base_xy_yaw = [float(v) for v in launch.get("base_xy_yaw", [0.0, 0.0, 0.0])]
        self.free_qpos_adr = self._free_joint_adr()
        self.original_friction = self.model.geom_friction[:, 0].copy()
        segment.set_wait(launch.get("wait", "futex"), float(launch.get("spin_budget_us", 50.0)))
        m, d = self.model, self.data
        self.state = bridge.StateHeader(nq=m.nq, nv=m.nv, nu=m.nu, nbody=m.nbody, nsensordata=m.nsensordata,
                                        njacobian=len(self.jacobian_bodies), image_tick=NEVER)
        views = segment.state_views(self.state)
        self.jacobian_views = [views["body_jacobian"][i] for i in range(len(self.jacobian_bodies))]
        segment.bind(model=m, data=d)
        self.camera = None
        if launch.get("camera"):
            rgb, depth = segment.image_views()
            self.camera = EgoCamera(m, launch["camera"], rgb, depth)
        self.reset_home()

    def _free_joint_adr(self) -> int | None:
        for i in range(self.model.njnt):
            if self.model.jnt_type[i] == mujoco.mjtJoint.mjJNT_FREE:
                return int(self.model.jnt_qposadr[i])
        return None

    def reset_home(self) -> None:
        """Home keyframe, then the launch's base position and heading."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.home
        if self.free_qpos_adr is not None:
            a = self.free_qpos_adr
            x, y, yaw = self.base_xy_yaw
            self.data.qpos[a] += x
            self.data.qpos[a + 1] += y
            self.data.qpos[a + 3:a + 7] = _quat_mul(_yaw_quat(yaw), self.data.qpos[a + 3:a + 7])
        mujoco.mj_forward(self.model, self.data)

    def reset_episode(self, base_xy_yaw) -> None:
        """Everything a fresh sim of this model has at launch, with the base at `base_xy_yaw`: the model fields the
        commands change (PD bias gains, friction) back to their launch values, then `reset_home`. Nothing else in
        the model changes after launch, and `mj_resetData` clears all of MjData (time, warm start, contacts,
        warnings), so the next episode runs bit for bit as on a new sim (tests/sim_reuse.rs)."""
        m = self.model
        m.actuator_biasprm[:, :3] = 0.0
        m.geom_friction[:, 0] = self.original_friction
        self.base_xy_yaw = [float(v) for v in base_xy_yaw]
        self.reset_home()

    def _apply_requests(self, command: "bridge.CommandHeader") -> None:
        m, d = self.model, self.data
        flags = command.flags
        if flags & bridge.RESET_HOME:
            # Sim time keeps running across resets: it is the episode clock.
            ctrl, now = d.ctrl.copy(), d.time
            self.reset_home()
            d.ctrl[:] = ctrl
            d.time = now
        if flags & bridge.SET_FRICTION:
            friction = command.friction
            if not (friction > 0.0 and math.isfinite(friction)):
                raise LaunchError(f"friction must be a positive finite number, got {friction}")
            m.geom_friction[:, 0] = friction
        if self.free_qpos_adr is None:
            return
        a = self.free_qpos_adr
        if flags & bridge.SET_BASE_POSE:
            d.qpos[a:a + 7] = command.base_pose
            d.qvel[:] = 0.0
        if flags & bridge.ADD_BASE_VELOCITY:
            d.qvel[a:a + 6] += command.base_velocity_delta

    def run(self) -> None:
        m, d = self.model, self.data
        segment = self.segment
        warning_stats = d.warning
        state = self.state
        tick, busy = 0, 0.0
        mujoco.mj_step1(m, d)
        while True:
            for view, body_id in zip(self.jacobian_views, self.jacobian_bodies):
                mujoco.mj_jacBody(m, d, view, None, body_id)
            if tick % WARNING_REFRESH_TICKS == 0:
                state.warnings = sum(w.number for w in warning_stats)
            state.tick, state.time, state.sim_busy_s, state.ncon = tick, d.time, busy, d.ncon
            command = segment.exchange(state)
            flags = command.flags
            if flags & bridge.QUIT:
                return
            start = time.perf_counter()
            if flags & bridge.RESET_EPISODE:
                # As at launch: reset, then the `mj_step1` before the first publish. Other requests and steps wait
                # for the next command.
                self.reset_episode(command.base_pose[:3])
                mujoco.mj_step1(m, d)
                tick += 1
                busy += time.perf_counter() - start
                continue
            if flags & (bridge.RESET_HOME | bridge.SET_BASE_POSE | bridge.ADD_BASE_VELOCITY | bridge.SET_FRICTION):
                self._apply_requests(command)
                mujoco.mj_step1(m, d)
            decimation = command.decimation
            if decimation >= 1:
                mujoco.mj_step2(m, d)
                if decimation > 1:
                    mujoco.mj_step(m, d, nstep=decimation - 1)
            mujoco.mj_step1(m, d)
            tick += 1
            if flags & bridge.RENDER:
                if self.camera is None:
                    raise LaunchError("a frame was requested but the launch configured no camera")
                self.camera.render(d)
                state.image_tick = tick
            busy += time.perf_counter() - start


def main(segment_name: str, parent_pid: int) -> int:
    import sys
    import traceback

    try:
        segment = bridge.Segment.attach(segment_name, parent_pid)
    except ValueError as err:
        print(f"gaitgap_sim: {err}", file=sys.stderr)
        return 3
    segment.set_status(bridge.STATUS_ATTACHED)
    try:
        launch = json.loads(segment.launch_request())
        sim = Sim(segment, launch)
        segment.write_handshake(json.dumps(handshake(sim.model, sim.jacobian_bodies)))
        segment.set_status(bridge.STATUS_READY)
        sim.run()
    except ConnectionError as err:
        print(f"gaitgap_sim: {err}", file=sys.stderr)
        return 4
    except (LaunchError, CameraError, ValueError, FileNotFoundError) as err:
        segment.write_error(str(err))
        print(f"gaitgap_sim: {err}", file=sys.stderr)
        return 2
    except Exception:  # noqa: BLE001 - any crash must reach the policy process as text
        text = traceback.format_exc()
        segment.write_error(text)
        print(text, file=sys.stderr)
        return 2
    segment.set_status(bridge.STATUS_EXITED)
    return 0
