//! `gaitgap stand`: hold the home pose through the bridge and report drift and speed.

use std::time::Instant;

use anyhow::Context;
use gaitgap::control::StandController;
use gaitgap::paths::ProjectPaths;
use gaitgap::session::{Session, SessionOptions};
use serde::Serialize;

use crate::WaitArg;

/// Options of `gaitgap stand`.
#[derive(clap::Args, Clone)]
pub struct StandArgs {
    /// Robot: h1 or go2.
    #[arg(long)]
    pub robot: String,
    /// Sim time to stand [s].
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Scene name under scenes/ or path to an MJCF world.
    #[arg(long, default_value = "flat")]
    pub scene: String,
    /// How the two processes wait for each other.
    #[arg(long, value_enum, default_value_t = WaitArg::Hybrid)]
    pub wait: WaitArg,
    /// Spin budget of the hybrid wait [µs].
    #[arg(long, default_value_t = 50.0)]
    pub spin_budget_us: f64,
    /// Physics steps per control tick.
    #[arg(long, default_value_t = 1)]
    pub decimation: u32,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// What a stand run measured.
#[derive(Serialize, Debug, Clone)]
pub struct StandReport {
    pub robot: String,
    pub scene: String,
    pub wait: String,
    pub sim_seconds: f64,
    pub ticks: u64,
    pub base_height_start_m: f64,
    pub base_height_end_m: f64,
    /// End minus start.
    pub base_height_drift_m: f64,
    /// Largest |height − start| seen on any tick.
    pub max_base_height_deviation_m: f64,
    pub wall_seconds: f64,
    pub ticks_per_s: f64,
    pub real_time_factor: f64,
    pub mujoco_warnings: u32,
}

/// Runs the stand controller for `ticks` control ticks in an open session.
pub fn stand_ticks(session: &mut Session, ticks: u64) -> anyhow::Result<(f64, f64, f64, f64)> {
    let controller = StandController::new(&session.robot)?;
    let mut command = session.robot.new_command();
    let start_height = session.state().base_pos().z;
    let mut max_dev: f64 = 0.0;
    let wall = Instant::now();
    for _ in 0..ticks {
        controller.update(session.state(), &mut command);
        let state = session.step(&command)?;
        max_dev = max_dev.max((state.base_pos().z - start_height).abs());
    }
    let wall_s = wall.elapsed().as_secs_f64();
    Ok((start_height, session.state().base_pos().z, max_dev, wall_s))
}

pub fn stand_report(args: &StandArgs) -> anyhow::Result<StandReport> {
    let paths = ProjectPaths::discover();
    let mut options = SessionOptions::new(&args.robot);
    options.scene = args.scene.clone();
    options.wait = args.wait.strategy(args.spin_budget_us);
    options.decimation = args.decimation;
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        anyhow::bail!(
            "--seconds must be a positive number of seconds, got {}",
            args.seconds
        );
    }
    let mut session = Session::start(&paths, &options)
        .with_context(|| format!("starting {} in scene {}", args.robot, args.scene))?;
    let ticks = (args.seconds / session.control_dt()).round() as u64;
    let (start, end, max_dev, wall_s) = stand_ticks(&mut session, ticks)?;
    let sim_seconds = session.state().time;
    let warnings = session.warnings();
    session.close()?;
    Ok(StandReport {
        robot: args.robot.clone(),
        scene: args.scene.clone(),
        wait: format!("{:?}", args.wait).to_lowercase(),
        sim_seconds,
        ticks,
        base_height_start_m: start,
        base_height_end_m: end,
        base_height_drift_m: end - start,
        max_base_height_deviation_m: max_dev,
        wall_seconds: wall_s,
        ticks_per_s: ticks as f64 / wall_s,
        real_time_factor: sim_seconds / wall_s,
        mujoco_warnings: warnings,
    })
}

fn print_report(r: &StandReport) {
    println!(
        "{:<4} stood {:.1} s in `{}` ({} ticks, wait {}): base height {:.3} → {:.3} m, drift {:+.1} mm \
         (max {:.1} mm); {:.0} ticks/s, {:.0}× real time, {} MuJoCo warnings",
        r.robot,
        r.sim_seconds,
        r.scene,
        r.ticks,
        r.wait,
        r.base_height_start_m,
        r.base_height_end_m,
        r.base_height_drift_m * 1e3,
        r.max_base_height_deviation_m * 1e3,
        r.ticks_per_s,
        r.real_time_factor,
        r.mujoco_warnings
    );
}

pub fn run(args: &StandArgs) -> anyhow::Result<()> {
    let report = stand_report(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_report(&report);
    }
    Ok(())
}
