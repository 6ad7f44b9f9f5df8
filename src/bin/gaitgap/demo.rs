//! `gaitgap demo`: the built-in episodes (scenes/episodes/demo.json.gz on scenes/house_*), the oracle policy, three
//! embodiments — flash (ideal motion), Go2 and H1 walking closed-loop — and one comparison table: the embodiment gap.

use std::path::PathBuf;

use gaitgap::campaign::ErrorCounts;
use gaitgap::control::ExecutionMode;
use gaitgap::eval::{evaluate, EvalConfig, EvalSummary};
use gaitgap::nav::FlashCollision;
use gaitgap::paths::ProjectPaths;
use serde::Serialize;

use crate::eval::{table_cells, Variant};
use crate::run_args::{check_strict, describe_fall_check, error_warning, RunArgs};

/// Options of `gaitgap demo`.
#[derive(clap::Args)]
pub struct DemoArgs {
    /// Output folder (one sub-folder per embodiment; re-running resumes).
    #[arg(long, default_value = "runs/demo")]
    pub out: PathBuf,
    /// Evaluate only the first N episodes.
    #[arg(long)]
    pub limit: Option<usize>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Episodes run at once, each a sim/controller pair pinned to its own core (default: one per core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Do not write MCAP logs (the demo logs every episode by default).
    #[arg(long)]
    pub no_log: bool,
    /// Skip the remote row (an image-seeing policy served over HTTP on the H1).
    #[arg(long)]
    pub no_remote: bool,
    /// Skip the learned row (the committed LatentPilot model, models/latentpilot, in flash).
    #[arg(long)]
    pub no_learned: bool,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub log: crate::log_args::LogArgs,
}

#[derive(Serialize)]
struct Row {
    embodiment: String,
    summary: EvalSummary,
}

/// What every extra row of the demo runs with.
struct RowSetup<'a> {
    args: &'a DemoArgs,
    paths: &'a ProjectPaths,
    episodes: &'a std::path::Path,
    out: &'a std::path::Path,
    record: Option<gaitgap::recorder::RecordConfig>,
    workers: usize,
}

/// The policy of the remote row: it sees the depth image (InternNav's protocol), so the whole remote path runs —
/// render, PNG and JPEG encoding, HTTP, the kit's server, chunks — on a fresh clone without a model or a GPU.
const REMOTE_POLICY: &str = "gaitgap_policy.examples:DepthExplorer";

/// The remote row: the H1 driven by [`REMOTE_POLICY`] served by the kit on loopback, one server per worker.
fn remote_row(setup: &RowSetup<'_>) -> anyhow::Result<Row> {
    let RowSetup {
        args,
        paths,
        episodes,
        out,
        workers,
        ..
    } = *setup;
    let record = setup.record.clone();
    use gaitgap::policy::remote::{RemoteConfig, RemoteProtocol, ServerPool};
    use gaitgap::robot::{CameraConfig, CameraPreset};
    let label = "H1, closed-loop, depth explorer over HTTP (not VLN)".to_string();
    if !args.json {
        eprintln!("gaitgap demo: {label} …");
    }
    let mut children = Vec::new();
    let mut urls = Vec::new();
    for _ in 0..workers {
        let (child, url) =
            crate::serve_policy::spawn_local(paths, REMOTE_POLICY, "internvla", &paths.root)?;
        children.push(child);
        urls.push(url);
    }
    let servers = ServerPool::new(RemoteConfig {
        // The demo's camera size: 640×480 frames triple its run time on 2 cores.
        camera: CameraConfig::preset(CameraPreset::R2rCe),
        ..RemoteConfig::new(urls, RemoteProtocol::Internvla)
    });
    let summary = servers.map_err(anyhow::Error::from).and_then(|servers| {
        let config = EvalConfig {
            limit: args.limit,
            policy: gaitgap::policy::PolicyKind::Remote,
            servers: Some(servers),
            max_actions: 60,
            flash_collision: args.run.flash_collision(),
            fall_check: args.run.fall_check(),
            record,
            workers,
            ..EvalConfig::new(
                "h1",
                ExecutionMode::ClosedLoop,
                episodes.to_path_buf(),
                out.join("h1-remote"),
            )
        };
        Ok(evaluate(paths, &config, &mut progress_lines(args.json))?)
    });
    for mut child in children {
        let _ = child.kill();
        let _ = child.wait();
    }
    Ok(Row {
        embodiment: label,
        summary: summary?,
    })
}

/// The committed model the learned row runs (trained by `models/latentpilot/recipe.sh`).
const LEARNED_MODEL: &str = "models/latentpilot/model.safetensors";

/// The learned row: the committed LatentPilot model on the built-in episodes in flash, in-process.
fn learned_row(setup: &RowSetup<'_>) -> anyhow::Result<Row> {
    let RowSetup {
        args,
        paths,
        episodes,
        out,
        workers,
        ..
    } = *setup;
    let record = setup.record.clone();
    use gaitgap::policy::latentpilot::{LatentPilotFactory, LatentPilotModel};
    let label = "flash, LatentPilot (learned in-repo, sees RGB)".to_string();
    if !args.json {
        eprintln!("gaitgap demo: {label} …");
    }
    let weights = paths.root.join(LEARNED_MODEL);
    let model = LatentPilotModel::load(&weights).map_err(|e| {
        anyhow::anyhow!("the learned row's model: {e} (skip the row with --no-learned)")
    })?;
    let config = EvalConfig {
        limit: args.limit,
        policy: gaitgap::policy::PolicyKind::Latentpilot,
        factory: Some(std::sync::Arc::new(LatentPilotFactory::new(
            std::sync::Arc::new(model),
        ))),
        flash_collision: args.run.flash_collision(),
        fall_check: args.run.fall_check(),
        record,
        workers,
        ..EvalConfig::new(
            "h1",
            ExecutionMode::Flash,
            episodes.to_path_buf(),
            out.join("flash-latentpilot"),
        )
    };
    Ok(Row {
        embodiment: label,
        summary: evaluate(paths, &config, &mut progress_lines(args.json))?,
    })
}

/// One line per finished episode on stderr (none with `--json`).
fn progress_lines(quiet: bool) -> impl FnMut(&gaitgap::campaign::Progress) {
    let mut last_len = 0;
    move |p| {
        if !quiet && p.done != last_len {
            last_len = p.done;
            if let Some(record) = &p.last {
                let e = &record.episode;
                eprintln!(
                    "  [{}/{}] episode {}: {} after {} actions",
                    p.done,
                    p.total,
                    e.episode_id,
                    e.termination().as_str(),
                    e.actions
                );
            }
        }
    }
}

/// The flash row's label: which ideal motion it is.
fn flash_label(rule: FlashCollision) -> String {
    match rule {
        FlashCollision::Slide => "flash (ideal motion, sliding: VLN-CE)".into(),
        FlashCollision::Cancel => "flash (ideal motion, cancel: VLN-PE)".into(),
        FlashCollision::None => "flash (ideal motion, through walls)".into(),
    }
}

pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    // The demo logs at the R2R-CE camera size unless told otherwise: 640×480 frames triple its run time on 2 cores.
    let mut log_args = args.log.clone();
    if log_args.camera.is_none() {
        log_args.camera = Some("r2r-ce".to_string());
    }
    let record = if args.no_log {
        None
    } else {
        log_args.record_config(true)?
    };
    let workers = crate::eval::workers_arg(args.workers)?;
    let paths = ProjectPaths::discover();
    let episodes = paths.scenes_dir().join("episodes").join("demo.json.gz");
    let out = if args.out.is_absolute() {
        args.out.clone()
    } else {
        paths.root.join(&args.out)
    };
    let embodiments: [(String, &str, ExecutionMode); 3] = [
        (
            flash_label(args.run.flash_collision()),
            "h1",
            ExecutionMode::Flash,
        ),
        ("Go2, closed-loop".into(), "go2", ExecutionMode::ClosedLoop),
        ("H1, closed-loop".into(), "h1", ExecutionMode::ClosedLoop),
    ];
    let mut rows = Vec::new();
    for (label, robot, mode) in embodiments {
        let folder = match mode {
            ExecutionMode::Flash => "flash".to_string(),
            _ => robot.to_string(),
        };
        let config = EvalConfig {
            limit: args.limit,
            flash_collision: args.run.flash_collision(),
            fall_check: args.run.fall_check(),
            record: record.clone(),
            workers,
            ..EvalConfig::new(robot, mode, episodes.clone(), out.join(folder))
        };
        if !args.json {
            eprintln!("gaitgap demo: {label} …");
        }
        let summary = evaluate(&paths, &config, &mut progress_lines(args.json))?;
        rows.push(Row {
            embodiment: label,
            summary,
        });
    }
    let setup = RowSetup {
        args,
        paths: &paths,
        episodes: &episodes,
        out: &out,
        record: record.clone(),
        workers,
    };
    if !args.no_learned {
        rows.push(learned_row(&setup)?);
    }
    if !args.no_remote {
        rows.push(remote_row(&setup)?);
    }
    let mut errors = ErrorCounts::default();
    for row in &rows {
        errors.total += row.summary.errors.total;
        for (kind, n) in &row.summary.errors.by_kind {
            *errors.by_kind.entry(*kind).or_default() += n;
        }
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
        return check_strict(args.run.strict, &errors);
    }
    println!();
    println!("oracle policy on {} ({} episodes), unless the row says otherwise; VLN-PE layout, VLN-CE success (STOP required) beside it", episodes.display(), rows.first().map_or(0, |r| r.summary.aggregate.episodes));
    println!("| embodiment | NE (m) | FR (%) | StR (%) | OS (%) | SR (%) | SPL (%) | nDTW (%) | SR VLN-CE (%) | SPL VLN-CE (%) | episodes/min |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &rows {
        let a = &row.summary.aggregate;
        println!(
            "| {} | {} | {:.1} | {:.1} | {:.1} |",
            row.embodiment,
            table_cells(a, Variant::VlnPe),
            100.0 * a.vln_ce.sr.rate,
            100.0 * a.vln_ce.spl.mean,
            row.summary.episodes_per_minute,
        );
    }
    for row in &rows {
        if let Some(warning) = error_warning(&row.summary.errors, row.summary.aggregate.episodes) {
            println!("{}: {warning}", row.embodiment);
        }
    }
    for row in rows.iter().filter(|r| {
        r.summary.results.settings.remote_protocol.is_some()
            || r.summary.results.settings.policy == gaitgap::policy::PolicyKind::Latentpilot
    }) {
        println!(
            "{}: {}",
            row.embodiment,
            row.summary.results.policy_time.describe()
        );
    }
    println!(
        "falls checked {}; results: {}/{{flash,go2,h1{}{}}}/results.json and episodes.csv",
        describe_fall_check(args.run.fall_check()),
        out.display(),
        if args.no_learned {
            ""
        } else {
            ",flash-latentpilot"
        },
        if args.no_remote { "" } else { ",h1-remote" }
    );
    if !args.no_remote {
        println!(
            "a real model server on the H1: gaitgap eval --robot h1 --episodes FILE --out DIR --policy http://HOST:5801 \
             --policy-protocol streamvln|internvla (README, \"Evaluating a VLN model server\")"
        );
    }
    check_strict(args.run.strict, &errors)
}
