//! End-to-end tests of the H1 capture-point (DCM) stepping controller through the real sim: velocity tracking,
//! stepping in place, a 15° turn, pushes, low friction and determinism, on flat ground.
//!
//! Each episode is one or more `gaitgap::scenario::WalkPlan`s run back to back on a `BareGait` (the controller
//! alone on a new session, from reset), ending at the first fall by VLN-PE's rule with the H1 profile's rule (`robots/h1/robot.toml`):
//! |pitch| > 35°, |roll| > 15°, or the pelvis less than 0.5 m above (lowest ankle z − 0.0758 m).

use gaitgap::control::h1_dcm::{H1Dcm, H1DcmConfig};
use gaitgap::control::{Locomotion, VelocityCommand};
use gaitgap::paths::ProjectPaths;
use gaitgap::robot::RobotState;
use gaitgap::scenario::{BareGait, Perturbation, Scenario, WalkPlan, WalkReport};
use gaitgap::session::{Session, SessionOptions};

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// Episode length of the acceptance tests [s].
const EPISODE_S: f64 = 10.0;

/// What one episode does: walks run back to back on one robot; the last one is the measured walk.
#[derive(Clone, Debug)]
struct Episode {
    walks: Vec<WalkPlan>,
    /// Walk the controller's settle first, under the measured walk's command, and measure from its end instead of
    /// from reset: the settle holds the command at zero, so counting it would hide a fast gait.
    from_settle: bool,
}

impl Episode {
    fn walk(vx: f64) -> Episode {
        let command = VelocityCommand {
            vx,
            vy: 0.0,
            wz: 0.0,
        };
        Episode {
            walks: vec![WalkPlan::new(command, EPISODE_S)],
            from_settle: false,
        }
    }

    /// This episode with `perturbation` during its measured walk.
    fn with(mut self, perturbation: Perturbation) -> Episode {
        if let Some(walk) = self.walks.last_mut() {
            walk.perturbations.push(perturbation);
        }
        self
    }
}

/// What happened.
#[derive(Debug)]
struct Outcome {
    /// One report per walk run (the settle first, with `from_settle`); a fall ends the episode.
    reports: Vec<WalkReport>,
    /// Base pose (x, y, z, qw, qx, qy, qz) after every tick.
    trajectory: Vec<[f64; 7]>,
    /// Controller time per tick [µs].
    controller_us: Vec<f64>,
    steps: u64,
}

impl Outcome {
    /// The last walk run.
    fn measured(&self) -> &WalkReport {
        self.reports.last().expect("at least one walk ran")
    }

    fn forward(&self) -> f64 {
        let walk = self.measured();
        walk.end.x - walk.start.x
    }

    fn drift(&self) -> f64 {
        self.measured().distance_m
    }

    /// Sim time of the fall [s], if any walk ended in one.
    fn fell_at(&self) -> Option<f64> {
        self.reports
            .iter()
            .find_map(|walk| walk.outcome.fall().map(|fall| fall.time_s))
    }

    /// Base yaw change over all walks, unwrapped [deg].
    fn yaw_change_deg(&self) -> f64 {
        self.reports.iter().map(|walk| walk.yaw_deg).sum()
    }

    fn median_controller_us(&self) -> f64 {
        let mut sorted = self.controller_us.clone();
        sorted.sort_by(f64::total_cmp);
        sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN)
    }
}

fn load_config() -> Result<H1DcmConfig, Box<dyn std::error::Error>> {
    let paths = ProjectPaths::discover();
    Ok(H1DcmConfig::load(&paths.robots_dir().join("h1/dcm.toml"))?)
}

/// Runs `episode` with the shipped `dcm.toml` controller alone on a new session, from reset.
fn run(episode: Episode) -> Result<Outcome, Box<dyn std::error::Error>> {
    let config = load_config()?;
    let paths = ProjectPaths::discover();
    let mut options = SessionOptions::new("h1");
    options.decimation = config.decimation;
    let session = Session::start(&paths, &options)?;
    let controller = H1Dcm::new(config, &session.robot)?;
    let mut body = BareGait::new(session, Box::new(controller), h1_fall_rule())?;
    let mut walks = episode.walks.clone();
    if episode.from_settle {
        let command = walks
            .last()
            .map_or(VelocityCommand::ZERO, |walk| walk.command);
        walks.insert(0, WalkPlan::new(command, body.gait().settle_s()));
    }
    let mut trajectory = Vec::new();
    let mut record = |state: &RobotState| {
        let p = state.base_pos();
        let q = state.world_from_base.rotation.into_inner();
        trajectory.push([p.x, p.y, p.z, q.w, q.i, q.j, q.k]);
    };
    let mut reports = Vec::new();
    for walk in &walks {
        let report = walk.run_observed(&mut body, &mut record)?;
        let ended = report.outcome.termination.is_some();
        reports.push(report);
        if ended {
            break;
        }
    }
    let outcome = Outcome {
        reports,
        trajectory,
        controller_us: body
            .update_times()
            .iter()
            .map(|d| d.as_secs_f64() * 1e6)
            .collect(),
        steps: body.gait().steps(),
    };
    body.close()?;
    let measured = outcome.measured();
    eprintln!(
        "{episode:?}: forward {:.3} m, lateral {:.3} m, yaw {:.2}°, fell_at {:?} ({}), steps {}, \
         controller median {:.2} µs/tick, real-time factor {:.1}",
        outcome.forward(),
        measured.end.y - measured.start.y,
        outcome.yaw_change_deg(),
        outcome.fell_at(),
        measured
            .outcome
            .termination_text
            .as_deref()
            .unwrap_or("no fall"),
        outcome.steps,
        outcome.median_controller_us(),
        measured.timing.real_time_factor,
    );
    Ok(outcome)
}

/// Walks `vx` for 10 s of commanded motion, measured from the end of the controller's settle.
fn assert_tracks(vx: f64) -> TestResult {
    let outcome = run(Episode {
        from_settle: true,
        ..Episode::walk(vx)
    })?;
    assert_eq!(outcome.fell_at(), None, "fell walking at {vx} m/s");
    let commanded = vx * EPISODE_S;
    let error = (outcome.forward() - commanded) / commanded;
    assert!(
        error.abs() <= 0.2,
        "walked {:.3} m in 10 s after the settle for {commanded:.3} m commanded ({:+.1} %)",
        outcome.forward(),
        100.0 * error
    );
    Ok(())
}

#[test]
fn walks_forward_at_0_25_m_per_s_within_20_percent() -> TestResult {
    assert_tracks(0.25)
}

#[test]
fn walks_forward_at_0_5_m_per_s_within_20_percent() -> TestResult {
    assert_tracks(0.5)
}

#[test]
fn steps_in_place_for_10_s_drifting_less_than_0_3_m() -> TestResult {
    let outcome = run(Episode::walk(0.0))?;
    assert_eq!(outcome.fell_at(), None);
    assert!(outcome.drift() < 0.3, "drifted {:.3} m", outcome.drift());
    assert!(outcome.steps >= 20, "only {} steps", outcome.steps);
    Ok(())
}

#[test]
fn survives_a_0_4_m_per_s_lateral_push_while_walking() -> TestResult {
    let outcome = run(Episode::walk(0.25).with(Perturbation::Push {
        at_s: 4.0,
        vx: 0.0,
        vy: 0.4,
    }))?;
    assert_eq!(outcome.fell_at(), None);
    Ok(())
}

#[test]
fn falls_after_a_1_5_m_per_s_lateral_push_while_walking() -> TestResult {
    let outcome = run(Episode::walk(0.25).with(Perturbation::Push {
        at_s: 4.0,
        vx: 0.0,
        vy: 1.5,
    }))?;
    assert!(outcome.fell_at().is_some(), "did not fall");
    Ok(())
}

#[test]
fn falls_on_friction_0_1_while_walking() -> TestResult {
    let outcome = run(Episode::walk(0.25).with(Perturbation::Friction { at_s: 3.0, mu: 0.1 }))?;
    assert!(outcome.fell_at().is_some(), "did not fall");
    Ok(())
}

#[test]
fn a_15_degree_yaw_rate_pulse_turns_15_plus_minus_3_degrees() -> TestResult {
    // 0.5236 rad/s for 0.5 s, once the robot is stepping, then 3 s of stepping in place.
    let pulse = VelocityCommand {
        vx: 0.0,
        vy: 0.0,
        wz: std::f64::consts::FRAC_PI_6,
    };
    let outcome = run(Episode {
        walks: vec![
            WalkPlan::new(VelocityCommand::ZERO, 2.0),
            WalkPlan::new(pulse, 0.5),
            WalkPlan::new(VelocityCommand::ZERO, 3.0),
        ],
        from_settle: false,
    })?;
    assert_eq!(outcome.fell_at(), None);
    let turned = outcome.yaw_change_deg();
    assert!((turned - 15.0).abs() <= 3.0, "turned {turned:.2}°");
    Ok(())
}

#[test]
fn same_run_twice_gives_a_bit_identical_trajectory() -> TestResult {
    let episode = Episode {
        walks: vec![WalkPlan {
            duration_s: 3.0,
            ..Episode::walk(0.5).walks[0].clone()
        }],
        from_settle: false,
    };
    let first = run(episode.clone())?;
    let second = run(episode)?;
    assert_eq!(first.trajectory.len(), second.trajectory.len());
    for (tick, (a, b)) in first.trajectory.iter().zip(&second.trajectory).enumerate() {
        let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "trajectories differ at tick {tick}: {a:?} vs {b:?}");
    }
    Ok(())
}

/// Walks every command of the `[command_limits]` grid of `dcm.toml` (each component at its bound, 0 or its other
/// bound: 27 commands) for 20 s through the walker, as `gaitgap walk` does: none may fall or get stuck, and each
/// must track its command (mean planar speed in the heading frame and mean yaw rate) within 20 %. The tracking is
/// printed; the README's table has it.
#[test]
fn every_command_of_the_limits_grid_walks_20_s_without_a_fall_tracking_within_20_percent(
) -> TestResult {
    let limits = load_config()?.command_limits;
    let paths = ProjectPaths::discover();
    let mut failures = Vec::new();
    let mut untracked = Vec::new();
    for command in limits.grid() {
        let report = Scenario::new("h1").walk(&paths, &WalkPlan::new(command, 20.0))?;
        let speed = command.vx.hypot(command.vy);
        let error =
            (report.mean_forward_m_s - command.vx).hypot(report.mean_lateral_m_s - command.vy);
        eprintln!(
            "({:+.2}, {:+.2}, {:+.2}): mean ({:+.3}, {:+.3}, {:+.3}), speed error {}, {}",
            command.vx,
            command.vy,
            command.wz,
            report.mean_forward_m_s,
            report.mean_lateral_m_s,
            report.mean_yaw_rate_rad_s,
            if speed > 0.0 {
                format!("{:.0} %", 100.0 * error / speed)
            } else {
                format!("{error:.3} m/s")
            },
            report
                .outcome
                .termination_text
                .as_deref()
                .unwrap_or("no fall")
        );
        if report.outcome.termination.is_some() {
            failures.push((command, report.outcome.termination_text));
        }
        // Issue 18's tracking target: the planar speed within 20 % of a moving command, the yaw rate within
        // 20 % of a turning one.
        if speed > 0.0 && error > TRACKING_TOLERANCE * speed {
            untracked.push((command, 100.0 * error / speed));
        }
        let yaw_error = (report.mean_yaw_rate_rad_s - command.wz).abs();
        if command.wz != 0.0 && yaw_error > TRACKING_TOLERANCE * command.wz.abs() {
            untracked.push((command, 100.0 * yaw_error / command.wz.abs()));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
    assert!(
        untracked.is_empty(),
        "commands tracked worse than {:.0} % (command, error %): {untracked:?}",
        100.0 * TRACKING_TOLERANCE
    );
    Ok(())
}

/// Largest tracking error of a grid command, as a fraction of the commanded speed or yaw rate.
const TRACKING_TOLERANCE: f64 = 0.2;

/// The H1 profile's fall rule (`robots/h1/robot.toml`).
fn h1_fall_rule() -> gaitgap::safety::FallConfig {
    gaitgap::profile::RobotProfile::load(&ProjectPaths::discover().robots_dir(), "h1")
        .unwrap_or_else(|e| panic!("h1: {e}"))
        .safety
        .fall
}
