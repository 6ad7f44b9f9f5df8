//! A robot walking in a scene: the session, its gait controller, the action executor and the fall/stuck
//! monitor, advanced together one control tick at a time. Falls and stuck events come from the physics and
//! are checked on every tick, never only at action boundaries.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::{Point3, UnitQuaternion};
use serde::Serialize;

use crate::control::gait::GaitError;
use crate::control::{
    ActionExecutor, ActionOutcome, ActionSizes, DiscreteAction, ExecutionMode, ExecutorConfig,
    ExecutorConfigError, ExecutorStep, Locomotion, Pose2, VelocityCommand,
};
use crate::log::LogError;
use crate::nav::{FlashCollision, OccupancyGrid};
use crate::noise::EpisodeNoise;
use crate::paths::ProjectPaths;
use crate::profile::{ProfileError, RobotProfile};
use crate::recorder::EpisodeRecorder;
use crate::robot::{CameraFrame, JointCommand, RobotError, RobotState};
use crate::safety::{FallCheck, SafetyConfig, SafetyError, SafetyMonitor, Termination};
use crate::session::{Session, SessionError, SessionOptions};

/// A hold that ends within this fraction of a physics step of a step boundary ends on that boundary (the sim's
/// clock is a sum of time steps, so `0.25 − t` is a hair off a whole number of them).
const HOLD_SLACK_STEPS: f64 = 1e-6;

/// A walker failure (not a fall or stuck event: those are outcomes, reported as [`Termination`]).
#[derive(Debug, thiserror::Error)]
pub enum WalkerError {
    /// The sim, bridge or robot binding failed.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// The gait controller could not be configured.
    #[error(transparent)]
    Gait(#[from] GaitError),
    /// The safety configuration is invalid.
    #[error(transparent)]
    Safety(#[from] SafetyError),
    /// The robot configuration is invalid.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The robot's `actions.toml` is invalid.
    #[error(transparent)]
    Executor(#[from] ExecutorConfigError),
    /// The robot's profile could not be loaded.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// The episode log could not be written.
    #[error("MCAP log: {0}")]
    Log(#[from] LogError),
}

/// How to start a walker.
#[derive(Clone, Debug)]
pub struct WalkerOptions {
    /// Robot, scene, start pose, wait strategy. Its decimation is replaced by the gait's.
    pub session: SessionOptions,
    /// How actions are executed (default closed-loop).
    pub mode: ExecutionMode,
    /// Action sizes and gains; `None` = the robot's `actions.toml` (or the defaults).
    pub executor: Option<ExecutorConfig>,
    /// Fall and stuck rules; `None` = the robot's defaults (VLN-PE's).
    pub safety: Option<SafetyConfig>,
    /// Zero-velocity standing (stepping in place for H1) before anything is commanded [s] (default 0.5: VLN-PE's
    /// warm-up of 100 physics steps at 200 Hz; at least the gait's own settle time).
    pub warmup_s: f64,
    /// This episode's noise (default none): physical terms go to the sim, signal terms and pushes apply per tick.
    pub noise: Option<EpisodeNoise>,
    /// The robot's profile, loaded once by the caller (default: loaded from `robots/<session.robot>/`).
    pub profile: Option<Arc<RobotProfile>>,
    /// Flash FORWARDs are collision-checked on this grid (default none: no check).
    pub flash_collision: Option<FlashMotion>,
    /// When falls and stuck events end the episode (default: every tick).
    pub fall_check: FallCheck,
}

/// The collision check of flash FORWARDs: a rule and the grid it is checked on.
#[derive(Clone, Debug)]
pub struct FlashMotion {
    /// What a collision does.
    pub rule: FlashCollision,
    /// Where the robot's centre may be in the episode's scene: obstacles inflated by its footprint.
    pub grid: Arc<OccupancyGrid>,
}

impl WalkerOptions {
    /// Defaults for `robot`.
    pub fn new(robot: &str) -> WalkerOptions {
        WalkerOptions {
            session: SessionOptions::new(robot),
            mode: ExecutionMode::ClosedLoop,
            executor: None,
            safety: None,
            warmup_s: 0.5,
            noise: None,
            profile: None,
            flash_collision: None,
            fall_check: FallCheck::Tick,
        }
    }
}

/// The result of one discrete action.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActionRun {
    /// How the action itself ended (None if the episode terminated first).
    pub outcome: Option<ActionOutcome>,
    /// Fall or stuck during the action.
    pub termination: Option<Termination>,
}

/// A walking robot.
pub struct Walker {
    session: Session,
    gait: Box<dyn Locomotion>,
    executor: ActionExecutor,
    safety: SafetyMonitor,
    command: JointCommand,
    home_base_height: f64,
    /// Base position at every control tick (the VLN-PE TL path).
    trajectory: Vec<Point3<f64>>,
    termination: Option<Termination>,
    started: Instant,
    recorder: Option<EpisodeRecorder>,
    noise: Option<EpisodeNoise>,
    flash_collision: Option<FlashMotion>,
    /// A collision moved the last flash teleport off the executor's goal: the goal follows the base at the action's
    /// end.
    flash_goal_moved: bool,
    /// The walker runs on a sim reset from an earlier episode (not one started for it).
    sim_reused: bool,
}

impl std::fmt::Debug for Walker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Walker")
            .field("robot", &self.session.robot.config.name)
            .field("gait", &self.gait.name())
            .field("time", &self.session.state().time)
            .finish()
    }
}

impl Walker {
    /// Starts the sim, binds the gait and stands for the warm-up.
    pub fn start(paths: &ProjectPaths, options: &WalkerOptions) -> Result<Walker, WalkerError> {
        Walker::start_reusing(paths, options, None)
    }

    /// [`start`](Self::start), on `reusable` when it runs the same launch (robot, scene, camera, decimation, wait,
    /// CPU, no physical noise): that sim is reset to a fresh one's state at the new start pose instead of starting
    /// another process. Otherwise `reusable` is closed and a new sim started.
    pub fn start_reusing(
        paths: &ProjectPaths,
        options: &WalkerOptions,
        reusable: Option<Session>,
    ) -> Result<Walker, WalkerError> {
        let profile = match &options.profile {
            Some(profile) => Arc::clone(profile),
            None => Arc::new(RobotProfile::load(
                &paths.robots_dir(),
                &options.session.robot,
            )?),
        };
        let gait_config = profile.gait.clone();
        let mut executor_config = options.executor.unwrap_or(profile.executor);
        executor_config.mode = options.mode;
        let mut session_options = options.session.clone();
        session_options.decimation = gait_config.decimation();
        if let Some(noise) = &options.noise {
            session_options.physical.clone_from(&noise.physical);
        }
        let (session, sim_reused) = match reusable {
            Some(mut session) if session.runs(&session_options) => {
                session.reset_episode(session_options.base_xy_yaw)?;
                (session, true)
            }
            other => {
                if let Some(old) = other {
                    // Best effort: a sim of another launch that does not quit in order is killed on drop.
                    let _ = old.close();
                }
                (Session::start(paths, &session_options)?, false)
            }
        };
        let gait = gait_config.build(&session.robot)?;
        let safety_config: SafetyConfig = options.safety.unwrap_or(profile.safety);
        let (_, home_base_height) = session.robot.home()?;
        let command = session.robot.new_command();
        let mut walker = Walker {
            session,
            gait,
            executor: ActionExecutor::new(executor_config),
            safety: SafetyMonitor::new(safety_config)?.with_check(options.fall_check),
            command,
            home_base_height,
            trajectory: Vec::new(),
            termination: None,
            started: Instant::now(),
            recorder: None,
            noise: options.noise.clone(),
            flash_collision: options.flash_collision.clone(),
            flash_goal_moved: false,
            sim_reused,
        };
        walker.gait.reset(walker.session.state());
        let warmup_s = options.warmup_s.max(walker.gait.settle_s());
        let warmup_ticks = (warmup_s / walker.session.control_dt()).round() as u64;
        for _ in 0..warmup_ticks {
            walker.tick(VelocityCommand::ZERO, false)?;
        }
        if options.mode == ExecutionMode::Flash {
            // Ideal motion starts exactly at the episode's start: the warm-up's stepping in place moved the base.
            let [x, y, yaw] = options.session.base_xy_yaw;
            walker.teleport(Pose2 { x, y, yaw })?;
        }
        walker.executor.reset(walker.session.state());
        walker.safety.reset();
        walker.trajectory.clear();
        walker
            .trajectory
            .push(Point3::from(walker.session.state().base_pos()));
        walker.started = Instant::now();
        if let Some(noise) = walker.noise.as_mut() {
            noise.start_pushes(walker.session.state().time);
        }
        Ok(walker)
    }

    /// The latest state.
    pub fn state(&self) -> &RobotState {
        self.session.state()
    }

    /// Whether the walker runs on a sim kept from an earlier episode ([`start_reusing`](Self::start_reusing)).
    pub fn sim_reused(&self) -> bool {
        self.sim_reused
    }

    /// The session (robot, maps, sim).
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// Mutable session access for physical perturbations (push, friction).
    pub fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    /// The gait controller's name.
    pub fn gait_name(&self) -> &'static str {
        self.gait.name()
    }

    /// The execution mode.
    pub fn mode(&self) -> ExecutionMode {
        self.executor.config().mode
    }

    /// Sizes of FORWARD and TURN.
    pub fn action_sizes(&self) -> ActionSizes {
        self.executor.config().sizes
    }

    /// The executor's current goal pose.
    pub fn goal(&self) -> Pose2 {
        self.executor.goal()
    }

    /// Base positions, one per control tick since the warm-up.
    pub fn trajectory(&self) -> &[Point3<f64>] {
        &self.trajectory
    }

    /// The first fall or stuck event, if any.
    pub fn termination(&self) -> Option<&Termination> {
        self.termination.as_ref()
    }

    /// Wall time since the warm-up ended [s].
    pub fn wall_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Records the rest of the episode into `recorder` (ticks, frames, actions, falls and stuck events).
    pub fn attach_recorder(&mut self, recorder: EpisodeRecorder) {
        self.recorder = Some(recorder);
    }

    /// Detaches the recorder (to finish it with the episode's metrics).
    pub fn take_recorder(&mut self) -> Option<EpisodeRecorder> {
        self.recorder.take()
    }

    /// The frame a decision is made on, rendered once at the current state without advancing physics (a
    /// zero-step exchange) when the policy needs it (`for_policy`) or the recorder wants decision frames; the
    /// recorder logs that same frame. `None` when neither needs one (nothing is rendered).
    pub fn decision_frame(&mut self, for_policy: bool) -> Result<Option<CameraFrame>, WalkerError> {
        let log_wants = self
            .recorder
            .as_ref()
            .is_some_and(EpisodeRecorder::wants_decision_frames);
        if !(for_policy || log_wants) {
            return Ok(None);
        }
        let frame = self.session.render_now(&self.command)?;
        if let Some(recorder) = self.recorder.as_mut().filter(|_| log_wants) {
            if !for_policy {
                recorder.camera(self.session.state(), frame)?;
                return Ok(None);
            }
            recorder.camera(self.session.state(), frame.clone())?;
        }
        Ok(Some(frame))
    }

    /// One control tick: gait update for `velocity`, physics, then the fall/stuck check. Returns the first
    /// termination (and keeps returning it).
    pub fn tick(
        &mut self,
        velocity: VelocityCommand,
        motion_commanded: bool,
    ) -> Result<Option<Termination>, WalkerError> {
        let decimation = self.session.decimation();
        self.tick_physics(velocity, motion_commanded, decimation)
    }

    /// Physics steps of the next tick of the action in progress: a whole control tick, or fewer where a fixed
    /// hold (VLN-PE's 0.25 s) ends inside it.
    fn physics_steps_now(&self) -> u32 {
        let decimation = self.session.decimation();
        match self.executor.hold_left_s(self.session.state()) {
            Some(left) => {
                let steps = (left / self.session.robot.model.timestep - HOLD_SLACK_STEPS).ceil();
                (steps.max(1.0) as u32).min(decimation)
            }
            None => decimation,
        }
    }

    /// [`tick`](Self::tick) over `physics_steps` physics steps (at most the decimation).
    fn tick_physics(
        &mut self,
        velocity: VelocityCommand,
        motion_commanded: bool,
        physics_steps: u32,
    ) -> Result<Option<Termination>, WalkerError> {
        let dt = f64::from(physics_steps) * self.session.robot.model.timestep;
        let frame_due = match &self.recorder {
            Some(recorder) => recorder.wants_frame(self.session.state().time + dt),
            None => false,
        };
        if frame_due {
            self.session.request_frame()?;
        }
        // Without noise the gait reads the true state and its command goes out as computed.
        let command = match self.noise.as_mut() {
            None => {
                self.gait
                    .update(self.session.state(), velocity, dt, &mut self.command);
                &self.command
            }
            Some(noise) => {
                let observed = noise.observe(self.session.state());
                self.gait.update(observed, velocity, dt, &mut self.command);
                if let Some([vx, vy]) = noise.push_due(self.session.state()) {
                    self.session.push(vx, vy);
                }
                noise.command(&self.command)
            }
        };
        let state = self.session.step_physics(command, physics_steps)?;
        self.trajectory.push(Point3::from(state.base_pos()));
        let fired = if self.termination.is_none() {
            self.termination = self.safety.check(state, motion_commanded);
            self.termination.is_some()
        } else {
            false
        };
        if let Some(recorder) = self.recorder.as_mut() {
            let frame = if frame_due {
                self.session.frame()?
            } else {
                None
            };
            recorder.tick(self.session.state(), velocity, frame)?;
            if let (true, Some(termination)) = (fired, &self.termination) {
                recorder.safety_event(termination)?;
            }
        }
        Ok(self.termination.clone())
    }

    /// Puts the base exactly at `pose` (flash embodiment): joints at home, level, velocities zeroed.
    fn teleport(&mut self, pose: Pose2) -> Result<(), WalkerError> {
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, pose.yaw);
        let base = [pose.x, pose.y, self.home_base_height, q.w, q.i, q.j, q.k];
        let state = self.session.teleport(base, &self.command)?;
        self.trajectory.push(Point3::from(state.base_pos()));
        self.gait.reset(self.session.state());
        if let Some(recorder) = self.recorder.as_mut() {
            recorder.tick(self.session.state(), VelocityCommand::ZERO, None)?;
        }
        Ok(())
    }

    /// Where a flash teleport to `pose` ends under the collision rule (the heading is never blocked).
    fn collision_checked(&mut self, pose: Pose2) -> Pose2 {
        let Some(motion) = &self.flash_collision else {
            return pose;
        };
        let here = self.session.state().base_pos();
        let from = nalgebra::Point2::new(here.x, here.y);
        let to = nalgebra::Point2::new(pose.x, pose.y);
        let end = motion.rule.constrain(&motion.grid, from, to);
        if end == to {
            return pose;
        }
        self.flash_goal_moved = true;
        Pose2 {
            x: end.x,
            y: end.y,
            ..pose
        }
    }

    /// Executes one discrete action to its end (or until a fall or stuck event).
    pub fn act(&mut self, action: DiscreteAction) -> Result<ActionRun, WalkerError> {
        if let Some(termination) = self.termination.clone() {
            return Ok(ActionRun {
                outcome: None,
                termination: Some(termination),
            });
        }
        let mut step = Some(self.executor.begin(action, self.session.state()));
        if let Some(recorder) = self.recorder.as_mut() {
            let time = self.session.state().time;
            recorder.action_started(time, action, self.executor.goal())?;
        }
        while let Some(current) = step {
            match current {
                ExecutorStep::Done(outcome) => {
                    if std::mem::take(&mut self.flash_goal_moved) {
                        // The next action moves from where the base is, not from where it would have been.
                        self.executor.reset(self.session.state());
                    }
                    if let Some(recorder) = self.recorder.as_mut() {
                        recorder.action_finished(self.session.state().time, &outcome)?;
                    }
                    let termination = self.safety.check_action_end(self.session.state());
                    if let Some(termination) = &termination {
                        self.termination = Some(termination.clone());
                        if let Some(recorder) = self.recorder.as_mut() {
                            recorder.safety_event(termination)?;
                        }
                    }
                    return Ok(ActionRun {
                        outcome: Some(outcome),
                        termination,
                    });
                }
                ExecutorStep::Teleport(pose) => {
                    let pose = self.collision_checked(pose);
                    self.teleport(pose)?
                }
                ExecutorStep::Drive(velocity) => {
                    let physics_steps = self.physics_steps_now();
                    if let Some(termination) = self.tick_physics(velocity, true, physics_steps)? {
                        return Ok(ActionRun {
                            outcome: None,
                            termination: Some(termination),
                        });
                    }
                }
            }
            step = self.executor.tick(self.session.state());
        }
        // The executor is idle only after `Done`, which returned above.
        Ok(ActionRun {
            outcome: None,
            termination: None,
        })
    }

    /// Stops the sim in order.
    pub fn close(self) -> Result<(), WalkerError> {
        Ok(self.session.close()?)
    }

    /// Ends the walker and keeps its sim, for the next episode of the same launch ([`start_reusing`](Self::start_reusing)).
    pub fn into_session(self) -> Session {
        self.session
    }
}
