//! A running robot in a scene: the sim process, the bridge and the robot's name maps, stepped one control
//! tick at a time with typed state and commands.

use std::path::PathBuf;
use std::time::Duration;

use serde::Serialize;

use crate::bridge::{
    command_flags, BridgeError, Capacity, LinkOptions, SimLink, SimProgram, WaitStrategy,
};
use crate::noise::PhysicalParams;
use crate::paths::ProjectPaths;
use crate::robot::{
    CameraConfig, CameraFrame, CameraMount, JointCommand, ModelInfo, Robot, RobotConfig,
    RobotError, RobotState,
};

/// A session failure.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The bridge or sim process failed.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// The robot configuration does not match the model.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The scene file does not exist.
    #[error("scene not found: {path} (give a scene name under scenes/ or a path to an MJCF file)")]
    SceneNotFound {
        /// Where it was looked for.
        path: PathBuf,
    },
    /// An option is out of range.
    #[error("invalid option: {0}")]
    Invalid(String),
}

/// How to start a session.
#[derive(Clone, Debug)]
pub struct SessionOptions {
    /// Robot name (`h1`, `go2`).
    pub robot: String,
    /// Scene name or MJCF path (default `flat`).
    pub scene: String,
    /// Initial base position x, y [m] and heading [rad] in the world (default 0, 0, 0).
    pub base_xy_yaw: [f64; 3],
    /// Physics steps per control tick (default 1: control at the physics rate).
    pub decimation: u32,
    /// How each side waits for the other (default hybrid: spin 50 µs, then futex — near-spin latency when the two
    /// processes have a core each, and no livelock when they share one).
    pub wait: WaitStrategy,
    /// Pin the sim process to this CPU (benchmarks).
    pub sim_cpu: Option<usize>,
    /// Forward the sim's stderr (default false; its tail is always kept for error messages).
    pub echo_sim_stderr: bool,
    /// The egocentric camera (default none: no image regions, no GL context in the sim).
    pub camera: Option<CameraConfig>,
    /// Physical noise the sim applies to the model before the first step (default none).
    pub physical: Option<PhysicalParams>,
}

impl SessionOptions {
    /// Defaults for `robot`.
    pub fn new(robot: &str) -> SessionOptions {
        SessionOptions {
            robot: robot.to_string(),
            scene: "flat".to_string(),
            base_xy_yaw: [0.0; 3],
            decimation: 1,
            wait: WaitStrategy::Hybrid {
                spin_budget: Duration::from_micros(50),
            },
            sim_cpu: None,
            echo_sim_stderr: false,
            camera: None,
            physical: None,
        }
    }
}

/// What a sim is launched with, apart from the start pose: two sessions with the same key run the same model the
/// same way, so one can be reset for the other's episode. None for a launch with physical noise (its model is drawn
/// per episode, and bumps are placed around the start).
fn reuse_key(options: &SessionOptions) -> Option<String> {
    if options.physical.is_some() {
        return None;
    }
    let (wait, spin_budget_us) = wait_name(options.wait);
    serde_json::to_string(&(
        &options.robot,
        &options.scene,
        options.decimation,
        wait,
        spin_budget_us,
        options.sim_cpu,
        options.echo_sim_stderr,
        &options.camera,
    ))
    .ok()
}

/// The launch request the sim reads from the segment.
#[derive(Serialize)]
struct LaunchRequest<'a> {
    scene: &'a str,
    robot: &'a str,
    base_xy_yaw: [f64; 3],
    jacobian_bodies: Vec<String>,
    wait: &'static str,
    spin_budget_us: f64,
    cpu: Option<usize>,
    camera: Option<&'a CameraConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    physical: Option<&'a PhysicalParams>,
}

fn wait_name(wait: WaitStrategy) -> (&'static str, f64) {
    match wait {
        WaitStrategy::Spin => ("spin", 0.0),
        WaitStrategy::Futex => ("futex", 0.0),
        WaitStrategy::Hybrid { spin_budget } => ("hybrid", spin_budget.as_secs_f64() * 1e6),
    }
}

/// A robot stepping in a scene.
#[derive(Debug)]
pub struct Session {
    /// The robot bound to the loaded model.
    pub robot: Robot,
    link: SimLink,
    state: RobotState,
    decimation: u32,
    camera: Option<(CameraConfig, CameraMount)>,
    /// [`reuse_key`] of the launch (None: never reused).
    reuse_key: Option<String>,
}

impl Session {
    /// Starts the sim with the robot in the scene and waits until it is ready.
    pub fn start(paths: &ProjectPaths, options: &SessionOptions) -> Result<Session, SessionError> {
        if options.decimation == 0 {
            return Err(SessionError::Invalid(
                "decimation must be at least 1".into(),
            ));
        }
        let config = RobotConfig::load_named(&paths.robots_dir(), &options.robot)?;
        let scene = paths.scene(&options.scene);
        if !scene.is_file() {
            return Err(SessionError::SceneNotFound { path: scene });
        }
        if let Some(camera) = &options.camera {
            camera.validate()?;
        }
        let robot_path = config.mjcf_path();
        let (wait, spin_budget_us) = wait_name(options.wait);
        let launch = LaunchRequest {
            scene: &scene.to_string_lossy(),
            robot: &robot_path.to_string_lossy(),
            base_xy_yaw: options.base_xy_yaw,
            jacobian_bodies: Robot::jacobian_bodies(&config),
            wait,
            spin_budget_us,
            cpu: options.sim_cpu,
            camera: options.camera.as_ref(),
            physical: options.physical.as_ref(),
        };
        let capacity = match &options.camera {
            Some(camera) => Capacity {
                image_width: camera.width,
                image_height: camera.height,
                ..Capacity::default()
            },
            None => Capacity::default(),
        };
        let launch =
            serde_json::to_string(&launch).map_err(|e| SessionError::Invalid(e.to_string()))?;
        let link = SimLink::launch(
            &launch,
            LinkOptions {
                program: SimProgram {
                    python: paths.python.clone(),
                    package_dir: paths.sim_package_dir(),
                    env: Vec::new(),
                    echo_stderr: options.echo_sim_stderr,
                },
                wait: options.wait,
                capacity,
                startup_timeout: Duration::from_secs(60),
                tick_timeout: Duration::from_secs(10),
            },
        )?;
        let model = ModelInfo::from_handshake(link.handshake())?;
        let camera = match &options.camera {
            Some(camera) => Some((camera.clone(), CameraMount::find(&model, &camera.name)?)),
            None => None,
        };
        let robot = Robot::bind(config, model)?;
        let mut state = robot.new_state();
        robot.observe(link.state(), &mut state);
        Ok(Session {
            robot,
            link,
            state,
            decimation: options.decimation,
            camera,
            reuse_key: reuse_key(options),
        })
    }

    /// Whether this sim can run an episode launched with `options` after [`reset_episode`](Self::reset_episode):
    /// the same robot, scene, camera, decimation, waits and CPU, and no physical noise on either.
    pub fn runs(&self, options: &SessionOptions) -> bool {
        self.reuse_key.is_some() && self.reuse_key == reuse_key(options)
    }

    /// The latest robot state.
    pub fn state(&self) -> &RobotState {
        &self.state
    }

    /// Control period: decimation × physics time step [s].
    pub fn control_dt(&self) -> f64 {
        f64::from(self.decimation) * self.robot.model.timestep
    }

    /// Sim process id.
    pub fn sim_pid(&self) -> u32 {
        self.link.sim_pid()
    }

    /// Wall time the sim spent in physics so far [s].
    pub fn sim_busy_s(&self) -> f64 {
        self.link.state().header.sim_busy_s
    }

    /// Cumulative MuJoCo warnings since load.
    pub fn warnings(&self) -> u32 {
        self.link.state().header.warnings
    }

    /// Path of the shared-memory segment.
    pub fn segment_path(&self) -> PathBuf {
        self.link.segment().path()
    }

    /// Sends `command` for one control tick and returns the state that follows.
    pub fn step(&mut self, command: &JointCommand) -> Result<&RobotState, SessionError> {
        self.step_physics(command, self.decimation)
    }

    /// Physics steps per control tick.
    pub fn decimation(&self) -> u32 {
        self.decimation
    }

    /// Sends `command` for `physics_steps` physics steps (a shortened tick) and returns the state that follows.
    pub fn step_physics(
        &mut self,
        command: &JointCommand,
        physics_steps: u32,
    ) -> Result<&RobotState, SessionError> {
        let decimation = physics_steps.max(1);
        let sim_command = self.link.command_mut();
        sim_command.header.decimation = decimation;
        self.robot.write_command(command, sim_command);
        let sim_state = self.link.step()?;
        self.robot.observe(sim_state, &mut self.state);
        Ok(&self.state)
    }

    /// Adds a velocity to the base before the next step (a push) [m/s, world frame].
    pub fn push(&mut self, vx: f64, vy: f64) {
        let header = &mut self.link.command_mut().header;
        header.flags |= command_flags::ADD_BASE_VELOCITY;
        header.base_velocity_delta = [vx, vy, 0.0, 0.0, 0.0, 0.0];
    }

    /// Sets the friction of every geom before the next step.
    pub fn set_friction(&mut self, friction: f64) -> Result<(), SessionError> {
        if !(friction.is_finite() && friction > 0.0) {
            return Err(SessionError::Invalid(format!(
                "friction must be > 0, got {friction}"
            )));
        }
        let header = &mut self.link.command_mut().header;
        header.flags |= command_flags::SET_FRICTION;
        header.friction = friction;
        Ok(())
    }

    /// Places the base exactly at `[x, y, z, qw, qx, qy, qz]` with zero velocity before the next step.
    pub fn set_base_pose(&mut self, pose: [f64; 7]) {
        let header = &mut self.link.command_mut().header;
        header.flags |= command_flags::SET_BASE_POSE;
        header.base_pose = pose;
    }

    /// Resets the joints to the `home` keyframe and puts the base exactly at `[x, y, z, qw, qx, qy, qz]` with zero
    /// velocity, without stepping physics (flash embodiment). Returns the state at the new pose.
    pub fn teleport(
        &mut self,
        pose: [f64; 7],
        command: &JointCommand,
    ) -> Result<&RobotState, SessionError> {
        let sim_command = self.link.command_mut();
        sim_command.header.flags |= command_flags::RESET_HOME | command_flags::SET_BASE_POSE;
        sim_command.header.base_pose = pose;
        sim_command.header.decimation = 0;
        self.robot.write_command(command, sim_command);
        let sim_state = self.link.step()?;
        self.robot.observe(sim_state, &mut self.state);
        Ok(&self.state)
    }

    /// Starts a new episode on this sim, with the base at `base_xy_yaw` (x [m], y [m], heading [rad]): the sim
    /// resets to exactly what a fresh sim of the same launch has (sim time 0, the home pose, launch friction and
    /// gains), without stepping. Saves the start-up (a new process, the scene compile and the renderer) when a
    /// worker runs several episodes of one scene; tests/sim_reuse.rs shows the episodes are bit-identical.
    pub fn reset_episode(&mut self, base_xy_yaw: [f64; 3]) -> Result<&RobotState, SessionError> {
        let [x, y, yaw] = base_xy_yaw;
        if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
            return Err(SessionError::Invalid(format!(
                "episode start must be finite, got x {x}, y {y}, heading {yaw}"
            )));
        }
        let command = self.robot.new_command();
        let sim_command = self.link.command_mut();
        // Requests left from the last episode (a push due on a tick that never came) do not carry over.
        sim_command.header.flags = command_flags::RESET_EPISODE;
        sim_command.header.base_pose = [x, y, yaw, 0.0, 0.0, 0.0, 0.0];
        sim_command.header.decimation = 0;
        self.robot.write_command(&command, sim_command);
        let sim_state = self.link.step()?;
        self.robot.observe(sim_state, &mut self.state);
        Ok(&self.state)
    }

    /// Asks the sim to render the camera after the next step (or teleport); read it with [`Session::frame`].
    pub fn request_frame(&mut self) -> Result<(), SessionError> {
        if self.camera.is_none() {
            return Err(SessionError::Invalid(
                "a camera frame was requested but the session has no camera; set SessionOptions::camera".into(),
            ));
        }
        self.link.command_mut().header.flags |= command_flags::RENDER;
        Ok(())
    }

    /// Renders the camera at the current state without advancing physics (a zero-step exchange: sim time and
    /// the robot do not move). For frames a policy decides on.
    pub fn render_now(&mut self, command: &JointCommand) -> Result<CameraFrame, SessionError> {
        self.request_frame()?;
        let sim_command = self.link.command_mut();
        sim_command.header.decimation = 0;
        self.robot.write_command(command, sim_command);
        let sim_state = self.link.step()?;
        self.robot.observe(sim_state, &mut self.state);
        self.frame()?.ok_or_else(|| {
            SessionError::Invalid("the sim did not render the requested frame".into())
        })
    }

    /// The frame rendered with the latest state, if one was requested for it.
    pub fn frame(&self) -> Result<Option<CameraFrame>, SessionError> {
        let Some((config, mount)) = &self.camera else {
            return Ok(None);
        };
        let sim = self.link.state();
        if sim.header.image_tick != sim.header.tick {
            return Ok(None);
        }
        let layout = self.link.segment().header().layout;
        let pixels = config.width as usize * config.height as usize;
        let mut rgb = vec![0u8; 3 * pixels];
        self.link.segment().read_bytes(layout.rgb, &mut rgb)?;
        let mut depth_bytes = vec![0u8; 4 * pixels];
        self.link
            .segment()
            .read_bytes(layout.depth, &mut depth_bytes)?;
        let depth_m = depth_bytes
            .chunks_exact(4)
            .map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let body = mount.body_id;
        let (p, q) = (
            &sim.xpos[3 * body..3 * body + 3],
            &sim.xquat[4 * body..4 * body + 4],
        );
        let world_from_body = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(p[0], p[1], p[2]),
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[0], q[1], q[2], q[3],
            )),
        );
        Ok(Some(CameraFrame {
            time: sim.header.time,
            intrinsics: config.intrinsics(),
            rgb,
            depth_m,
            world_from_camera: world_from_body * mount.body_from_camera,
        }))
    }

    /// The camera configuration, if the session has one.
    pub fn camera(&self) -> Option<&CameraConfig> {
        self.camera.as_ref().map(|(config, _)| config)
    }

    /// Stops the sim in order.
    pub fn close(self) -> Result<(), SessionError> {
        Ok(self.link.close()?)
    }
}
