//! `gaitgap demo`: the built-in episodes (scenes/episodes/demo.json.gz on scenes/house_*), the oracle policy, three
//! embodiments — flash (ideal motion), Go2 and H1 walking closed-loop — and one comparison table: the embodiment gap.

use std::path::PathBuf;

use gaitgap::control::ExecutionMode;
use gaitgap::eval::{evaluate, EvalConfig, EvalSummary, PolicyKind};
use gaitgap::metrics::MetricsConfig;
use gaitgap::paths::ProjectPaths;
use serde::Serialize;

use crate::eval::{table_cells, Variant};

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
    #[command(flatten)]
    pub log: crate::log_args::LogArgs,
}

#[derive(Serialize)]
struct Row {
    embodiment: &'static str,
    summary: EvalSummary,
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
    let embodiments: [(&'static str, &str, ExecutionMode); 3] = [
        ("flash (ideal motion)", "h1", ExecutionMode::Flash),
        ("Go2, closed-loop", "go2", ExecutionMode::ClosedLoop),
        ("H1, closed-loop", "h1", ExecutionMode::ClosedLoop),
    ];
    let mut rows = Vec::new();
    for (label, robot, mode) in embodiments {
        let folder = match mode {
            ExecutionMode::Flash => "flash".to_string(),
            _ => robot.to_string(),
        };
        let config = EvalConfig {
            robot: robot.to_string(),
            mode,
            policy: PolicyKind::Oracle,
            episodes: episodes.clone(),
            out: out.join(folder),
            limit: args.limit,
            seed: 0,
            metrics: MetricsConfig::default(),
            max_actions: 500,
            record: record.clone(),
            workers,
        };
        if !args.json {
            eprintln!("gaitgap demo: {label} …");
        }
        let mut last_len = 0;
        let summary = evaluate(&paths, &config, &mut |p| {
            if !args.json && p.done != last_len {
                last_len = p.done;
                if let Some(row) = &p.last {
                    eprintln!(
                        "  [{}/{}] episode {}: {} after {} actions",
                        p.done, p.total, row.episode_id, row.termination, row.actions
                    );
                }
            }
        })?;
        rows.push(Row {
            embodiment: label,
            summary,
        });
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
        return Ok(());
    }
    println!();
    println!("oracle policy on {} ({} episodes); VLN-PE layout, VLN-CE success (STOP required) beside it", episodes.display(), rows.first().map_or(0, |r| r.summary.aggregate.episodes));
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
    println!(
        "results: {}/{{flash,go2,h1}}/results.json and episodes.csv",
        out.display()
    );
    Ok(())
}
