//! End-to-end tests of the egocentric camera: rendered by MuJoCo in the sim, read through shared memory.

mod common;

use gaitgap::robot::{CameraConfig, CameraPreset};
use gaitgap::session::{Session, SessionOptions};

fn camera_session(robot: &str, scene: &str, camera: CameraConfig) -> Session {
    let options = SessionOptions {
        scene: scene.to_string(),
        camera: Some(camera),
        ..SessionOptions::new(robot)
    };
    Session::start(&common::paths(), &options)
        .unwrap_or_else(|e| panic!("starting {robot} with a camera: {e}"))
}

/// Depth at the image centre equals the distance along the optical axis to the floor plane, for both robots:
/// this checks that depth is metric and that the camera pose we compute matches the one MuJoCo rendered from.
#[test]
fn centre_depth_is_the_optical_axis_distance_to_the_floor() {
    for robot in ["h1", "go2"] {
        let mut session = camera_session(robot, "flat", CameraConfig::default());
        let command = session.robot.new_command();
        assert!(
            session.frame().expect("frame").is_none(),
            "no frame before one is requested"
        );
        session.request_frame().expect("request");
        session.step(&command).expect("step");
        let frame = session
            .frame()
            .expect("read")
            .expect("a frame was rendered");
        let k = frame.intrinsics;
        assert_eq!((k.width, k.height), (640, 480));
        assert_eq!(frame.rgb.len(), 640 * 480 * 3);
        let centre = (k.height as usize / 2) * k.width as usize + k.width as usize / 2;
        let axis = frame.world_from_camera.rotation * nalgebra::Vector3::z();
        let origin = frame.world_from_camera.translation.vector;
        assert!(
            axis.z < -0.1,
            "{robot}: the camera should look down, axis {axis:?}"
        );
        let expected = origin.z / -axis.z;
        let depth = f64::from(frame.depth_m[centre]);
        assert!(
            (depth - expected).abs() < 0.02 * expected,
            "{robot}: centre depth {depth:.3} m, floor along the axis {expected:.3} m (camera at {:.3} m)",
            origin.z
        );
        let mean = frame.rgb.iter().map(|&v| f64::from(v)).sum::<f64>() / frame.rgb.len() as f64;
        assert!(
            mean > 5.0 && mean < 250.0,
            "{robot}: image is blank ({mean})"
        );
        // A frame belongs to the state it was rendered with only.
        session.step(&command).expect("step");
        assert!(session.frame().expect("frame").is_none());
        session.close().expect("close");
    }
}

#[test]
fn h1_camera_is_about_1_25_m_high_and_sees_the_wall_ahead_nearer_than_the_floor() {
    let mut session = camera_session("h1", "wall", CameraConfig::preset(CameraPreset::R2rCe));
    let command = session.robot.new_command();
    session.request_frame().expect("request");
    session.step(&command).expect("step");
    let frame = session.frame().expect("read").expect("frame");
    assert_eq!(frame.depth_m.len(), 224 * 224);
    let height = frame.world_from_camera.translation.vector.z;
    assert!((height - 1.25).abs() < 0.08, "H1 camera at {height:.3} m");
    // The wall's near face is at x = 1.0 m; the centre ray meets it before the floor.
    let axis = frame.world_from_camera.rotation * nalgebra::Vector3::z();
    let origin = frame.world_from_camera.translation.vector;
    let to_wall = (1.0 - origin.x) / axis.x;
    let centre = 112 * 224 + 112;
    let depth = f64::from(frame.depth_m[centre]);
    assert!(
        (depth - to_wall).abs() < 0.03,
        "centre depth {depth:.3} m, wall along the axis {to_wall:.3} m"
    );
    session.close().expect("close");
}

#[test]
fn requesting_a_frame_without_a_camera_is_a_clear_error() {
    let mut session = common::session("go2");
    let err = session.request_frame().unwrap_err().to_string();
    assert!(err.contains("no camera"), "{err}");
    session.close().expect("close");
}

#[test]
fn a_camera_the_robot_lacks_is_refused_naming_the_cameras_it_has() {
    let camera = CameraConfig {
        name: "periscope".into(),
        ..CameraConfig::default()
    };
    let options = SessionOptions {
        camera: Some(camera),
        ..SessionOptions::new("go2")
    };
    let err = Session::start(&common::paths(), &options)
        .unwrap_err()
        .to_string();
    assert!(err.contains("periscope") && err.contains("ego"), "{err}");
}
