//! `gaitgap bench episode-start`: what an episode pays before its first action, with a new sim against a reused one.
//! Per round, interleaved: start a new sim (process, scene compile, renderer when a camera is on) and close it, then
//! reset a kept sim to a fresh one's state ([`Session::reset_episode`]); medians and the median of per-round ratios.
//! The warm-up stand that follows either is the same physics on both and not part of the difference.

use std::time::Instant;

use gaitgap::paths::ProjectPaths;
use gaitgap::robot::{CameraConfig, CameraPreset};
use gaitgap::session::{Session, SessionOptions};
use serde::Serialize;

/// Options of `gaitgap bench episode-start`.
#[derive(clap::Args)]
pub struct EpisodeStartArgs {
    /// Robots.
    #[arg(long, default_values_t = vec!["h1".to_string(), "go2".to_string()])]
    robot: Vec<String>,
    /// Scene.
    #[arg(long, default_value = "house_0")]
    scene: String,
    /// Rounds per configuration.
    #[arg(long, default_value_t = 7)]
    rounds: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct StartRow {
    robot: String,
    camera: &'static str,
    rounds: usize,
    /// A new sim until its first state, and its close [ms].
    new_sim_ms_median: f64,
    /// A kept sim reset for the next episode [ms].
    reset_ms_median: f64,
    /// Median over rounds of new / reset.
    ratio_median: f64,
}

fn ms(start: Instant) -> f64 {
    1e3 * start.elapsed().as_secs_f64()
}

fn row(
    paths: &ProjectPaths,
    args: &EpisodeStartArgs,
    robot: &str,
    camera: Option<(&'static str, CameraConfig)>,
) -> anyhow::Result<StartRow> {
    let options = SessionOptions {
        scene: args.scene.clone(),
        camera: camera.as_ref().map(|(_, c)| c.clone()),
        ..SessionOptions::new(robot)
    };
    let mut kept = Session::start(paths, &options)?;
    let (mut new_sim, mut reset, mut ratios) = (vec![], vec![], vec![]);
    for round in 0..args.rounds.max(1) {
        let t = Instant::now();
        let session = Session::start(paths, &options)?;
        session.close()?;
        let new_ms = ms(t);
        let t = Instant::now();
        // A different start each round, as consecutive episodes have.
        kept.reset_episode([0.1 * round as f64, -0.05 * round as f64, 0.3 * round as f64])?;
        let reset_ms = ms(t);
        new_sim.push(new_ms);
        reset.push(reset_ms);
        ratios.push(new_ms / reset_ms.max(1e-6));
    }
    kept.close()?;
    let m = crate::bench::median;
    Ok(StartRow {
        robot: robot.to_string(),
        camera: camera.map_or("none", |(name, _)| name),
        rounds: new_sim.len(),
        new_sim_ms_median: m(&new_sim),
        reset_ms_median: m(&reset),
        ratio_median: m(&ratios),
    })
}

pub fn run(args: &EpisodeStartArgs) -> anyhow::Result<()> {
    let paths = ProjectPaths::discover();
    let mut rows = Vec::new();
    for robot in &args.robot {
        rows.push(row(&paths, args, robot, None)?);
        let camera = CameraConfig::preset(CameraPreset::StreamVln);
        rows.push(row(&paths, args, robot, Some(("streamvln", camera)))?);
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
        return Ok(());
    }
    println!(
        "{} rounds each, interleaved (medians; the warm-up stand after either is the same and not included)",
        args.rounds
    );
    println!("| robot | camera | new sim + close (ms) | reset of a kept sim (ms) | new / reset |");
    println!("|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {:.0} | {:.2} | {:.0}× |",
            r.robot, r.camera, r.new_sim_ms_median, r.reset_ms_median, r.ratio_median
        );
    }
    Ok(())
}
