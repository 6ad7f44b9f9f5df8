//! `gaitgap bench bridge`: lockstep ticks per second through the bridge, per wait strategy and core placement,
//! against a pure-Python in-process loop that steps the same model with the same PD law in numpy — all in one
//! run, interleaved round by round, reported as medians and as the median of per-round ratios.

use std::process::Command;
use std::time::Duration;

use anyhow::{bail, Context};
use gaitgap::bridge::WaitStrategy;
use gaitgap::control::{StandController, VelocityCommand};
use gaitgap::paths::ProjectPaths;
use gaitgap::scenario::{hold_home, BareGait, Body, WalkPlan};
use gaitgap::session::{Session, SessionOptions};
use serde::Serialize;

#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Bridge ticks per second (H1 standing) per wait strategy, against an in-process Python loop.
    Bridge(BridgeArgs),
    /// Gait controller compute per control tick (median, p99) while walking through the bridge.
    Controller(ControllerArgs),
    /// End-to-end cost of episode logging: no log, log without camera, camera at each preset (interleaved rounds).
    Log(crate::bench_log::LogBenchArgs),
    /// Episodes per minute of the same small noise sweep with 1 and 2 parallel sim/controller pairs.
    Sweep(crate::sweep::SweepBenchArgs),
    /// A seeing policy's decision before it thinks: one render (RGB + depth), the JPEG, the depth PNG, per preset.
    Camera(crate::bench_camera::CameraBenchArgs),
    /// What an episode pays before its first action: a new sim against a reused one reset (interleaved rounds).
    EpisodeStart(crate::bench_episode_start::EpisodeStartArgs),
}

#[derive(clap::Args)]
pub struct ControllerArgs {
    /// Robots to measure.
    #[arg(long, default_values_t = vec!["go2".to_string(), "h1".to_string()])]
    robot: Vec<String>,
    /// Sim time to walk at 0.5 m/s [s].
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct ControllerRow {
    robot: String,
    gait: &'static str,
    ticks: usize,
    median_us: f64,
    p99_us: f64,
    max_us: f64,
}

fn controller(args: &ControllerArgs) -> anyhow::Result<()> {
    let paths = ProjectPaths::discover();
    let walk = WalkPlan::new(
        VelocityCommand {
            vx: 0.5,
            ..VelocityCommand::ZERO
        },
        args.seconds,
    );
    let mut rows = Vec::new();
    for robot in &args.robot {
        let mut body = BareGait::start(&paths, &SessionOptions::new(robot))?;
        walk.run_on(&mut body)?;
        let mut micros: Vec<f64> = body
            .update_times()
            .iter()
            .map(|d| d.as_secs_f64() * 1e6)
            .collect();
        let gait = body.gait_name();
        body.close()?;
        micros.sort_by(f64::total_cmp);
        let at = |q: f64| micros[((micros.len() - 1) as f64 * q).round() as usize];
        rows.push(ControllerRow {
            robot: robot.clone(),
            gait,
            ticks: micros.len(),
            median_us: at(0.5),
            p99_us: at(0.99),
            max_us: at(1.0),
        });
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        println!("| robot | gait | ticks | median µs | p99 µs | max µs |");
        println!("|---|---|---|---|---|---|");
        for r in &rows {
            println!(
                "| {} | {} | {} | {:.2} | {:.2} | {:.1} |",
                r.robot, r.gait, r.ticks, r.median_us, r.p99_us, r.max_us
            );
        }
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct BridgeArgs {
    /// Robot to stand.
    #[arg(long, default_value = "h1")]
    robot: String,
    /// Scene to stand in: a name under scenes/ or a path to an MJCF world. A house costs more per physics step than
    /// the flat floor: its static geoms go through collision detection every step.
    #[arg(long, default_value = "flat")]
    scene: String,
    /// Control ticks (= physics steps) per measurement.
    #[arg(long, default_value_t = 20_000)]
    ticks: u64,
    /// Rounds; each round measures every configuration once.
    #[arg(long, default_value_t = 5)]
    rounds: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// One configuration of the bridge run.
#[derive(Clone, Copy)]
struct Placement {
    name: &'static str,
    wait: WaitStrategy,
    policy_cpu: usize,
    sim_cpu: usize,
}

#[derive(Serialize)]
struct Row {
    configuration: String,
    median_ticks_per_s: f64,
    median_ratio_to_in_process: f64,
    ticks_per_s_by_round: Vec<f64>,
}

#[derive(Serialize)]
struct Report {
    robot: String,
    scene: String,
    ticks_per_measurement: u64,
    rounds: usize,
    cpus: usize,
    in_process_python_median_ticks_per_s: f64,
    in_process_python_ticks_per_s_by_round: Vec<f64>,
    rows: Vec<Row>,
}

fn cpu_count() -> usize {
    std::thread::available_parallelism()
        .map(usize::from)
        .unwrap_or(1)
}

/// The median of per-round values (0 for none: every bench runs at least one round).
pub fn median(values: &[f64]) -> f64 {
    gaitgap::math::median(values).unwrap_or(0.0)
}

/// The stand law by joint name, for the in-process loop.
fn stand_law_json(session: &Session) -> anyhow::Result<String> {
    let (home, _) = session.robot.home()?;
    let gains = session.robot.joints.gains_by_index(
        &session.robot.config.stand.gains,
        &session.robot.config.file(),
        "stand.gains",
    )?;
    let law: serde_json::Map<String, serde_json::Value> = session
        .robot
        .joints
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            (
                j.name.clone(),
                serde_json::json!({ "q": home[i], "kp": gains[i].kp, "kd": gains[i].kd }),
            )
        })
        .collect();
    Ok(serde_json::Value::Object(law).to_string())
}

fn in_process(
    paths: &ProjectPaths,
    session: &Session,
    args: &BridgeArgs,
    law: &str,
) -> anyhow::Result<f64> {
    let scene = paths.scene(&args.scene);
    let output = Command::new(&paths.python)
        .args(["-m", "gaitgap_sim.baseline"])
        .arg(&scene)
        .arg(session.robot.config.mjcf_path())
        .arg(args.ticks.to_string())
        .arg(law)
        .arg("0")
        .env("PYTHONPATH", paths.sim_package_dir())
        .output()
        .context("running the in-process Python loop")?;
    if !output.status.success() {
        bail!(
            "in-process loop failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let report: serde_json::Value = serde_json::from_slice(&output.stdout)?;
    report["ticks_per_s"]
        .as_f64()
        .context("in-process loop printed no ticks_per_s")
}

fn through_bridge(
    paths: &ProjectPaths,
    args: &BridgeArgs,
    placement: Placement,
) -> anyhow::Result<f64> {
    let allowed = gaitgap::bridge::affinity::allowed_cpus()
        .map_err(|e| anyhow::anyhow!("reading the thread's CPUs: {e}"))?;
    gaitgap::bridge::affinity::pin_current_thread(placement.policy_cpu).map_err(|e| {
        anyhow::anyhow!(
            "pinning the policy thread to CPU {}: {e}",
            placement.policy_cpu
        )
    })?;
    let mut options = SessionOptions::new(&args.robot);
    options.scene = args.scene.clone();
    options.wait = placement.wait;
    options.sim_cpu = Some(placement.sim_cpu);
    let result = (|| {
        let mut session = Session::start(paths, &options)?;
        hold_home(&mut session, args.ticks.min(500))?;
        let measured = hold_home(&mut session, args.ticks)?;
        session.close()?;
        anyhow::Ok(args.ticks as f64 / measured.wall_s)
    })();
    gaitgap::bridge::affinity::pin_current_thread_to(&allowed)
        .map_err(|e| anyhow::anyhow!("restoring the thread's CPUs: {e}"))?;
    result
}

pub fn run(which: &BenchCommand) -> anyhow::Result<()> {
    let args = match which {
        BenchCommand::Bridge(args) => args,
        BenchCommand::Controller(args) => return controller(args),
        BenchCommand::Log(args) => return crate::bench_log::run(args),
        BenchCommand::Sweep(args) => return crate::sweep::bench(args),
        BenchCommand::Camera(args) => return crate::bench_camera::run(args),
        BenchCommand::EpisodeStart(args) => return crate::bench_episode_start::run(args),
    };
    let paths = ProjectPaths::discover();
    let cpus = cpu_count();
    let mut placements = Vec::new();
    if cpus >= 2 {
        placements.push(Placement {
            name: "spin, sim and policy on separate cores",
            wait: WaitStrategy::Spin,
            policy_cpu: 1,
            sim_cpu: 0,
        });
        placements.push(Placement {
            name: "hybrid (spin 50 µs, then futex), separate cores",
            wait: WaitStrategy::Hybrid {
                spin_budget: Duration::from_micros(50),
            },
            policy_cpu: 1,
            sim_cpu: 0,
        });
        placements.push(Placement {
            name: "futex, separate cores",
            wait: WaitStrategy::Futex,
            policy_cpu: 1,
            sim_cpu: 0,
        });
    }
    placements.push(Placement {
        name: "futex, both on one core",
        wait: WaitStrategy::Futex,
        policy_cpu: 0,
        sim_cpu: 0,
    });

    // One short session to read the stand law the in-process loop must reproduce.
    let session = Session::start(&paths, &SessionOptions::new(&args.robot))?;
    StandController::new(&session.robot)?;
    let law = stand_law_json(&session)?;

    let mut baseline = Vec::new();
    let mut per_config: Vec<Vec<f64>> = vec![Vec::new(); placements.len()];
    for round in 0..args.rounds {
        baseline.push(in_process(&paths, &session, args, &law)?);
        for (i, placement) in placements.iter().enumerate() {
            per_config[i].push(through_bridge(&paths, args, *placement)?);
        }
        if !args.json {
            eprintln!("round {}/{} done", round + 1, args.rounds);
        }
    }
    session.close()?;
    let rows: Vec<Row> = placements
        .iter()
        .zip(&per_config)
        .map(|(p, values)| {
            let ratios: Vec<f64> = values.iter().zip(&baseline).map(|(v, b)| v / b).collect();
            Row {
                configuration: p.name.to_string(),
                median_ticks_per_s: median(values),
                median_ratio_to_in_process: median(&ratios),
                ticks_per_s_by_round: values.clone(),
            }
        })
        .collect();
    let report = Report {
        robot: args.robot.clone(),
        scene: args.scene.clone(),
        ticks_per_measurement: args.ticks,
        rounds: args.rounds,
        cpus,
        in_process_python_median_ticks_per_s: median(&baseline),
        in_process_python_ticks_per_s_by_round: baseline,
        rows,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    println!(
        "{} standing in {}, {} ticks × {} rounds, {} CPUs (median ticks/s; ratio = median of per-round ratios)",
        report.robot, report.scene, report.ticks_per_measurement, report.rounds, report.cpus
    );
    println!("| configuration | ticks/s | × in-process Python |");
    println!("|---|---|---|");
    println!(
        "| in-process Python loop (numpy PD), one core | {:.0} | 1.00 |",
        report.in_process_python_median_ticks_per_s
    );
    for row in &report.rows {
        println!(
            "| bridge: {} | {:.0} | {:.2} |",
            row.configuration, row.median_ticks_per_s, row.median_ratio_to_in_process
        );
    }
    Ok(())
}
