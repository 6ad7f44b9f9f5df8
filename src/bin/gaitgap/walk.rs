//! `gaitgap walk` (a velocity command for a while) and `gaitgap act` (a list of discrete actions).

use anyhow::{bail, Context};
use gaitgap::control::{DiscreteAction, ExecutionMode, Pose2, VelocityCommand};
use gaitgap::math::wrap_angle;
use gaitgap::paths::ProjectPaths;
use gaitgap::safety::Termination;
use gaitgap::walker::{Walker, WalkerOptions};
use serde::Serialize;

use crate::WaitArg;

/// Options shared by `walk` and `act`.
#[derive(clap::Args, Clone)]
pub struct RobotArgs {
    /// Robot: h1 or go2.
    #[arg(long)]
    pub robot: String,
    /// Scene name under scenes/ or path to an MJCF world.
    #[arg(long, default_value = "flat")]
    pub scene: String,
    /// Friction coefficient of every geom (feet and floor), set when walking starts.
    #[arg(long)]
    pub friction: Option<f64>,
    /// How the two processes wait for each other.
    #[arg(long, value_enum, default_value_t = WaitArg::Hybrid)]
    pub wait: WaitArg,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Options of `gaitgap walk`.
#[derive(clap::Args)]
pub struct WalkArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Forward speed [m/s].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub vx: f64,
    /// Leftward speed [m/s].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub vy: f64,
    /// Yaw rate [rad/s].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub wz: f64,
    /// How long to walk [s of sim time].
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// A push `T:VX:VY`: at T seconds after walking starts, add (VX, VY) m/s to the base velocity (world frame).
    #[arg(long)]
    pub push: Vec<String>,
}

/// Options of `gaitgap act`.
#[derive(clap::Args)]
pub struct ActArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Actions, e.g. "F F F L L R S" (F forward 0.25 m, L/R turn 15°, S stop; codes 0–3 also work).
    #[arg(long)]
    pub actions: String,
    /// How actions are executed.
    #[arg(long = "exec", value_enum, default_value_t = ExecArg::ClosedLoop)]
    pub exec: ExecArg,
}

/// Execution mode on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ExecArg {
    /// Drive to each goal pose on the measured pose.
    ClosedLoop,
    /// VLN-PE's open-loop 0.25 s commands.
    Vlnpe,
    /// Teleport (ideal motion).
    Flash,
}

impl ExecArg {
    pub fn mode(self) -> ExecutionMode {
        match self {
            ExecArg::ClosedLoop => ExecutionMode::ClosedLoop,
            ExecArg::Vlnpe => ExecutionMode::Vlnpe,
            ExecArg::Flash => ExecutionMode::Flash,
        }
    }
}

#[derive(Clone, Copy)]
struct Push {
    at_s: f64,
    vx: f64,
    vy: f64,
}

fn parse_push(text: &str) -> anyhow::Result<Push> {
    let parts: Vec<&str> = text.split(':').collect();
    let numbers: Result<Vec<f64>, _> = parts.iter().map(|p| p.trim().parse::<f64>()).collect();
    match numbers {
        Ok(n) if n.len() == 3 && n.iter().all(|v| v.is_finite()) && n[0] >= 0.0 => Ok(Push {
            at_s: n[0],
            vx: n[1],
            vy: n[2],
        }),
        _ => bail!("--push `{text}` is not T:VX:VY (seconds ≥ 0 after walking starts, then m/s), e.g. 4:0:0.5"),
    }
}

fn start(args: &RobotArgs, mode: ExecutionMode) -> anyhow::Result<Walker> {
    let paths = ProjectPaths::discover();
    let mut options = WalkerOptions::new(&args.robot);
    options.session.scene = args.scene.clone();
    options.session.wait = args.wait.strategy(50.0);
    options.mode = mode;
    let mut walker = Walker::start(&paths, &options)
        .with_context(|| format!("starting {} in scene {}", args.robot, args.scene))?;
    if let Some(mu) = args.friction {
        walker.session_mut().set_friction(mu)?;
    }
    Ok(walker)
}

/// The outcome part of a report.
#[derive(Serialize)]
pub struct Outcome {
    /// "ok", "fall" or "stuck".
    pub outcome: &'static str,
    /// Why it ended, with the measured values.
    pub termination: Option<Termination>,
    /// Human-readable termination.
    pub termination_text: Option<String>,
}

fn outcome_of(termination: Option<&Termination>) -> Outcome {
    Outcome {
        outcome: termination.map(Termination::as_str).unwrap_or("ok"),
        termination: termination.cloned(),
        termination_text: termination.map(ToString::to_string),
    }
}

#[derive(Serialize)]
struct WalkReport {
    robot: String,
    gait: &'static str,
    command_vx_m_s: f64,
    command_vy_m_s: f64,
    command_wz_rad_s: f64,
    seconds: f64,
    distance_m: f64,
    commanded_distance_m: f64,
    distance_error_pct: f64,
    forward_m: f64,
    lateral_m: f64,
    yaw_deg: f64,
    commanded_yaw_deg: f64,
    #[serde(flatten)]
    outcome: Outcome,
    sim_seconds: f64,
    wall_seconds: f64,
    real_time_factor: f64,
}

pub fn walk(args: &WalkArgs) -> anyhow::Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        bail!("--seconds must be a positive number, got {}", args.seconds);
    }
    for (name, value) in [("--vx", args.vx), ("--vy", args.vy), ("--wz", args.wz)] {
        if !value.is_finite() || value.abs() > 2.0 {
            bail!("{name} {value} is outside ±2 (m/s or rad/s)");
        }
    }
    let mut pushes: Vec<Push> = args
        .push
        .iter()
        .map(|p| parse_push(p))
        .collect::<anyhow::Result<_>>()?;
    pushes.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
    let mut walker = start(&args.robot, ExecutionMode::ClosedLoop)?;
    let start_pose = Pose2::of_base(walker.state());
    let t0 = walker.state().time;
    let command = VelocityCommand {
        vx: args.vx,
        vy: args.vy,
        wz: args.wz,
    };
    let mut yaw = 0.0;
    let mut last_yaw = start_pose.yaw;
    let mut next_push = 0;
    while walker.state().time - t0 < args.seconds - 1e-9 {
        if let Some(push) = pushes.get(next_push) {
            if walker.state().time - t0 >= push.at_s - 1e-9 {
                walker.session_mut().push(push.vx, push.vy);
                next_push += 1;
            }
        }
        let moving = command != VelocityCommand::ZERO;
        if walker.tick(command, moving)?.is_some() {
            break;
        }
        let now = Pose2::of_base(walker.state());
        yaw += wrap_angle(now.yaw - last_yaw);
        last_yaw = now.yaw;
    }
    let end = Pose2::of_base(walker.state());
    let (dx, dy) = (end.x - start_pose.x, end.y - start_pose.y);
    let (s, c) = start_pose.yaw.sin_cos();
    let elapsed = walker.state().time - t0;
    let speed = args.vx.hypot(args.vy);
    let commanded_distance = speed * args.seconds;
    let distance = dx.hypot(dy);
    let wall = walker.wall_s();
    let report = WalkReport {
        robot: args.robot.robot.clone(),
        gait: walker.gait_name(),
        command_vx_m_s: args.vx,
        command_vy_m_s: args.vy,
        command_wz_rad_s: args.wz,
        seconds: args.seconds,
        distance_m: distance,
        commanded_distance_m: commanded_distance,
        distance_error_pct: if commanded_distance > 0.0 {
            100.0 * (distance - commanded_distance) / commanded_distance
        } else {
            0.0
        },
        forward_m: c * dx + s * dy,
        lateral_m: -s * dx + c * dy,
        yaw_deg: yaw.to_degrees(),
        commanded_yaw_deg: (args.wz * args.seconds).to_degrees(),
        outcome: outcome_of(walker.termination()),
        sim_seconds: elapsed,
        wall_seconds: wall,
        real_time_factor: elapsed / wall,
    };
    walker.close()?;
    if args.robot.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "{} ({}) walked {:.2} s at vx {:.2} vy {:.2} wz {:.2}: distance {:.3} m (commanded {:.3} m, {:+.1} %), \
             forward {:.3} m, lateral {:+.3} m, yaw {:+.1}° (commanded {:+.1}°); {}; {:.0}× real time",
            report.robot,
            report.gait,
            report.sim_seconds,
            args.vx,
            args.vy,
            args.wz,
            report.distance_m,
            report.commanded_distance_m,
            report.distance_error_pct,
            report.forward_m,
            report.lateral_m,
            report.yaw_deg,
            report.commanded_yaw_deg,
            report.outcome.termination_text.as_deref().unwrap_or("no fall, not stuck"),
            report.real_time_factor
        );
    }
    Ok(())
}

#[derive(Serialize)]
struct ActReport {
    robot: String,
    gait: &'static str,
    exec: &'static str,
    actions_requested: usize,
    actions_executed: usize,
    actions_timed_out: usize,
    stopped: bool,
    distance_m: f64,
    yaw_deg: f64,
    ideal_x_m: f64,
    ideal_y_m: f64,
    ideal_yaw_deg: f64,
    final_x_m: f64,
    final_y_m: f64,
    final_yaw_deg: f64,
    position_error_m: f64,
    yaw_error_deg: f64,
    #[serde(flatten)]
    outcome: Outcome,
    sim_seconds: f64,
    wall_seconds: f64,
    real_time_factor: f64,
}

pub fn act(args: &ActArgs) -> anyhow::Result<()> {
    let actions = DiscreteAction::parse_list(&args.actions)?;
    if actions.is_empty() {
        bail!("--actions is empty; give e.g. \"F F L S\"");
    }
    let mut walker = start(&args.robot, args.exec.mode())?;
    let sizes = walker.action_sizes();
    let start_pose = Pose2::of_base(walker.state());
    let t0 = walker.state().time;
    let mut ideal = start_pose;
    let (mut executed, mut timed_out, mut stopped) = (0, 0, false);
    let mut yaw = 0.0;
    let mut last_yaw = start_pose.yaw;
    for action in &actions {
        let run = walker.act(*action)?;
        if let Some(outcome) = run.outcome {
            executed += 1;
            timed_out += usize::from(outcome.timed_out);
            let (forward, turn) = action.displacement(&sizes);
            ideal = ideal.moved(forward, turn);
        }
        let now = Pose2::of_base(walker.state());
        yaw += wrap_angle(now.yaw - last_yaw);
        last_yaw = now.yaw;
        if run.termination.is_some() {
            break;
        }
        if *action == DiscreteAction::Stop {
            stopped = true;
            break;
        }
    }
    let end = Pose2::of_base(walker.state());
    let elapsed = walker.state().time - t0;
    let wall = walker.wall_s();
    let report = ActReport {
        robot: args.robot.robot.clone(),
        gait: walker.gait_name(),
        exec: walker.mode().as_str(),
        actions_requested: actions.len(),
        actions_executed: executed,
        actions_timed_out: timed_out,
        stopped,
        distance_m: (end.x - start_pose.x).hypot(end.y - start_pose.y),
        yaw_deg: yaw.to_degrees(),
        ideal_x_m: ideal.x,
        ideal_y_m: ideal.y,
        ideal_yaw_deg: ideal.yaw.to_degrees(),
        final_x_m: end.x,
        final_y_m: end.y,
        final_yaw_deg: (start_pose.yaw + yaw).to_degrees(),
        position_error_m: (end.x - ideal.x).hypot(end.y - ideal.y),
        yaw_error_deg: wrap_angle(ideal.yaw - end.yaw).to_degrees(),
        outcome: outcome_of(walker.termination()),
        sim_seconds: elapsed,
        wall_seconds: wall,
        real_time_factor: if wall > 0.0 { elapsed / wall } else { 0.0 },
    };
    walker.close()?;
    if args.robot.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "{} ({}, {}): {} of {} actions ({} timed out) in {:.2} s: moved {:.3} m, turned {:+.1}°; final pose \
             ({:.3}, {:.3}, {:.1}°) vs ideal ({:.3}, {:.3}, {:.1}°): error {:.3} m, {:+.1}°; {}; {:.0}× real time",
            report.robot,
            report.gait,
            report.exec,
            report.actions_executed,
            report.actions_requested,
            report.actions_timed_out,
            report.sim_seconds,
            report.distance_m,
            report.yaw_deg,
            report.final_x_m,
            report.final_y_m,
            report.final_yaw_deg,
            report.ideal_x_m,
            report.ideal_y_m,
            report.ideal_yaw_deg,
            report.position_error_m,
            report.yaw_error_deg,
            report.outcome.termination_text.as_deref().unwrap_or("no fall, not stuck"),
            report.real_time_factor
        );
    }
    Ok(())
}
