//! End-to-end tests of the bridge through the real sim: standing, name maps, the PD law, and the layout.

mod common;

use gaitgap::control::pd::pd_torque;
use gaitgap::control::StandController;

#[test]
fn both_robots_stand_five_seconds_within_three_centimetres() {
    for robot in ["h1", "go2"] {
        let mut session = common::session(robot);
        let controller = StandController::new(&session.robot).expect("stand gains");
        let mut command = session.robot.new_command();
        let start = session.state().base_pos().z;
        let ticks = (5.0 / session.control_dt()).round() as usize;
        let mut worst: f64 = 0.0;
        for _ in 0..ticks {
            controller.update(session.state(), &mut command);
            let z = session.step(&command).expect("step").base_pos().z;
            worst = worst.max((z - start).abs());
        }
        assert!((session.state().time - 5.0).abs() < 1e-9);
        assert!(
            worst < 0.03,
            "{robot}: base height moved {worst:.4} m from {start:.3} m"
        );
        assert_eq!(session.warnings(), 0, "{robot}: MuJoCo warnings");
        session.close().expect("close");
    }
}

#[test]
fn go2_maps_are_built_from_names_not_declaration_order() {
    let session = common::session("go2");
    let joints = &session.robot.joints;
    // Actuators are declared FR, FL, RR, RL; qpos runs FL, FR, RL, RR after the 7 free-joint values.
    let fr = &joints.joints()[joints.index("FR_hip_joint").expect("FR")];
    let fl = &joints.joints()[joints.index("FL_hip_joint").expect("FL")];
    assert_eq!((fr.actuator_id, fl.actuator_id), (0, 3));
    assert_eq!((fl.qpos_adr, fr.qpos_adr), (7, 10));
    for joint in joints.joints() {
        let actuator = &session.robot.model.actuators[joint.actuator_id];
        assert_eq!(
            actuator.joint, joint.name,
            "actuator {} drives {}",
            actuator.name, joint.name
        );
    }
    session.close().expect("close");
}

#[test]
fn a_command_to_one_named_joint_moves_that_joint_only() {
    // Would fail if commands were written in qpos order instead of actuator order: the FL calf is the 3rd
    // actuated joint in qpos order, but actuator 2 is the FR calf, which would then be driven to −2.4 rad.
    // The FR calf may move a little because the body sags onto the bent leg; it must stay far from −2.4.
    let mut session = common::session("go2");
    let controller = StandController::new(&session.robot).expect("stand");
    let mut command = session.robot.new_command();
    let fl_calf = session
        .robot
        .joints
        .index("FL_calf_joint")
        .expect("FL calf");
    let fr_calf = session
        .robot
        .joints
        .index("FR_calf_joint")
        .expect("FR calf");
    let fr_start = session.state().q[fr_calf];
    for _ in 0..200 {
        controller.update(session.state(), &mut command);
        command.q_target[fl_calf] = -2.4;
        session.step(&command).expect("step");
    }
    let state = session.state();
    assert!(
        (state.q[fl_calf] + 2.4).abs() < 0.1,
        "FL calf at {}",
        state.q[fl_calf]
    );
    assert!(
        (state.q[fr_calf] - fr_start).abs() < 0.25,
        "FR calf moved to {}",
        state.q[fr_calf]
    );
    session.close().expect("close");
}

#[test]
fn sim_applies_the_lowcmd_law_clipped_to_the_torque_limits() {
    let mut session = common::session("h1");
    let mut command = session.robot.new_command();
    let n = command.kp.len();
    for i in 0..n {
        command.q_target[i] = 0.1 * (i as f64 % 3.0) - 0.1;
        command.dq_target[i] = 0.05;
        command.kp[i] = 50.0 + 10.0 * i as f64;
        command.kd[i] = 2.0;
        command.tau_ff[i] = 1.5;
    }
    let before = session.state().clone();
    let after = session.step(&command).expect("step").clone();
    for (i, joint) in session.robot.joints.joints().iter().enumerate() {
        let expected = pd_torque(
            command.q_target[i],
            command.dq_target[i],
            command.kp[i],
            command.kd[i],
            command.tau_ff[i],
            before.q[i],
            before.dq[i],
            joint.torque_limit,
        );
        let applied = after.applied_torque[i];
        assert!(
            (applied - expected).abs() < 1e-9 * expected.abs().max(1.0),
            "{}: applied {applied}, law gives {expected}",
            joint.name
        );
    }
    // Some joints hit their limit (ankles: 40 N·m), so clipping was exercised.
    assert!(session
        .robot
        .joints
        .joints()
        .iter()
        .enumerate()
        .any(|(i, j)| after.applied_torque[i].abs() == j.torque_limit[1]));
    session.close().expect("close");
}

#[test]
fn every_robot_in_every_scene_steps_one_second_without_warnings() {
    let paths = common::paths();
    let scenes: Vec<String> = std::fs::read_dir(paths.scenes_dir())
        .expect("scenes/")
        .filter_map(Result::ok)
        .filter(|e| e.path().join("scene.xml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(scenes.contains(&"flat".to_string()));
    for scene in &scenes {
        for robot in ["h1", "go2"] {
            let mut options = gaitgap::session::SessionOptions::new(robot);
            options.scene = scene.clone();
            let mut session = gaitgap::session::Session::start(&paths, &options).expect("start");
            let controller = StandController::new(&session.robot).expect("stand");
            let mut command = session.robot.new_command();
            while session.state().time < 1.0 - 1e-9 {
                controller.update(session.state(), &mut command);
                session.step(&command).expect("step");
            }
            assert_eq!(session.warnings(), 0, "{robot} in {scene}");
            session.close().expect("close");
        }
    }
}

#[test]
fn same_commands_give_a_bit_identical_trajectory() {
    let run = || {
        let mut session = common::session("h1");
        let controller = StandController::new(&session.robot).expect("stand");
        let mut command = session.robot.new_command();
        let mut trace = Vec::new();
        for tick in 0..500 {
            controller.update(session.state(), &mut command);
            if tick == 100 {
                session.push(0.0, 0.3);
            }
            trace.push(session.step(&command).expect("step").base_pos());
        }
        session.close().expect("close");
        trace
    };
    assert_eq!(run(), run());
}
