"""In-process reference loop for `gaitgap bench bridge`: the same model, stepped by Python in one process, with
the same per-joint PD law computed in numpy every physics step — what the bridge is measured against.

    python -m gaitgap_sim.baseline SCENE ROBOT TICKS LAW_JSON [CPU]

LAW_JSON maps joint name -> {"q": target [rad], "kp": [N m/rad], "kd": [N m s/rad]}; the feed-forward torque is the
joint's `qfrc_bias` (gravity compensation), as the stand controller sends it. Prints one JSON object.
"""

from __future__ import annotations

import json
import os
import sys
import time

import mujoco
import numpy as np

from .scene import compile_scene, home_qpos


def main(argv: list[str]) -> int:
    scene, robot, ticks, law = argv[1], argv[2], int(argv[3]), json.loads(argv[4])
    if len(argv) > 5:
        os.sched_setaffinity(0, {int(argv[5])})
    model = compile_scene(scene, robot)
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    mujoco.mj_forward(model, data)
    actuators = [model.actuator(i) for i in range(model.nu)]
    joints = [model.joint(a.trnid[0]) for a in actuators]
    qadr = np.array([j.qposadr[0] for j in joints])
    dadr = np.array([j.dofadr[0] for j in joints])
    q_target = np.array([law[j.name]["q"] for j in joints])
    kp = np.array([law[j.name]["kp"] for j in joints])
    kd = np.array([law[j.name]["kd"] for j in joints])
    lo, hi = model.actuator_ctrlrange[:, 0].copy(), model.actuator_ctrlrange[:, 1].copy()
    start_z = float(data.qpos[2])

    def tick() -> None:
        tau = data.qfrc_bias[dadr] + kp * (q_target - data.qpos[qadr]) - kd * data.qvel[dadr]
        np.clip(tau, lo, hi, out=tau)
        data.ctrl[:] = tau
        mujoco.mj_step(model, data)

    for _ in range(min(ticks, 500)):  # warm-up, as the bridge runs get
        tick()
    start = time.perf_counter()
    for _ in range(ticks):
        tick()
    wall = time.perf_counter() - start
    print(json.dumps({"ticks": ticks, "wall_s": wall, "ticks_per_s": ticks / wall,
                      "base_height_drift_m": float(data.qpos[2]) - start_z}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
