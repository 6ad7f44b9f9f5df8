//! `gaitgap eval`: a policy on an episode file with one embodiment, with a progress bar and VLN-PE's table.

use std::path::PathBuf;

use gaitgap::campaign::Progress;
use gaitgap::eval::{evaluate, EvalConfig, EvalSummary};
use gaitgap::metrics::{Aggregate, MetricsConfig};
use gaitgap::paths::ProjectPaths;

use crate::run_args::{check_strict, describe_fall_check, error_warning, RunArgs, ShardArgs};

use crate::walk::ExecArg;

/// Options of `gaitgap eval`.
#[derive(clap::Args, Clone)]
pub struct EvalArgs {
    /// Robot: a folder under robots/ (h1, go2; with --exec flash the body is teleported, but its footprint is
    /// the one collisions are checked with).
    #[arg(long)]
    pub robot: String,
    /// How actions are executed.
    #[arg(long = "exec", value_enum, default_value_t = ExecArg::ClosedLoop)]
    pub exec: ExecArg,
    /// Episode file in the R2R-CE layout (.json or .json.gz).
    #[arg(long)]
    pub episodes: PathBuf,
    /// Output folder (re-running into it resumes).
    #[arg(long)]
    pub out: PathBuf,
    /// Evaluate only the first N episodes.
    #[arg(long)]
    pub limit: Option<usize>,
    /// Seed of the random policy.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Episodes run at once, each a sim/controller pair pinned to its own core (default: one per core; with
    /// policy servers, one per server). No result depends on it.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Start a new sim for every episode instead of resetting the worker's sim of the same scene (slower; for
    /// checking that reuse changes nothing).
    #[arg(long)]
    pub fresh_sims: bool,
    /// Success radius [m].
    #[arg(long, default_value_t = 3.0)]
    pub success_distance: f64,
    /// Action cap per episode, STOP included.
    #[arg(long, default_value_t = 500)]
    pub max_actions: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub policy: crate::policy_args::PolicyArgs,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub shard: ShardArgs,
    #[command(flatten)]
    pub log: crate::log_args::LogArgs,
}

fn progress_printer(quiet: bool) -> impl FnMut(&Progress) {
    let bar = crate::progress::ProgressBar::new(quiet);
    move |p: &Progress| {
        let last = p
            .last
            .as_ref()
            .map(|r| {
                format!(
                    " | ep {} {} ({} actions)",
                    r.episode.episode_id,
                    r.episode.termination().as_str(),
                    r.episode.actions
                )
            })
            .unwrap_or_default();
        bar.show(p.done, p.total, p.run_now, p.elapsed_s, &last);
    }
}

/// Which metric definitions a table cell shows.
#[derive(Clone, Copy)]
pub enum Variant {
    /// VLN-CE / habitat.
    VlnCe,
    /// VLN-PE.
    VlnPe,
}

/// NE (m), FR, StR, OS, SR, SPL, nDTW (%) of one variant, in VLN-PE's column order, joined by ` | `.
pub fn table_cells(a: &Aggregate, variant: Variant) -> String {
    let (ne, os, sr, spl, ndtw) = match variant {
        Variant::VlnCe => (
            a.vln_ce.ne_m.mean,
            a.vln_ce.os.rate,
            a.vln_ce.sr.rate,
            a.vln_ce.spl.mean,
            a.vln_ce.ndtw.mean,
        ),
        Variant::VlnPe => (
            a.vln_pe.ne_m.mean,
            a.vln_pe.os.rate,
            a.vln_pe.sr.rate,
            a.vln_pe.spl.mean,
            a.vln_pe.ndtw.mean,
        ),
    };
    let percent = [a.fall_rate.rate, a.stuck_rate.rate, os, sr, spl, ndtw]
        .map(|v| format!("{:.1}", 100.0 * v));
    format!("{ne:.2} | {}", percent.join(" | "))
}

/// VLN-PE's layout (NE FR StR OS SR SPL) plus nDTW and TL, one row per variant.
pub fn print_table(title: &str, summary: &EvalSummary) {
    let a = &summary.aggregate;
    println!(
        "{title}: {} episodes ({} kept from an earlier run)",
        a.episodes, summary.resumed
    );
    println!(
        "| variant | NE (m) | FR (%) | StR (%) | OS (%) | SR (%) | SPL (%) | nDTW (%) | TL (m) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    println!(
        "| VLN-CE | {} | {:.2} |",
        table_cells(a, Variant::VlnCe),
        a.vln_ce.tl_m.mean
    );
    println!(
        "| VLN-PE | {} | {:.2} |",
        table_cells(a, Variant::VlnPe),
        a.vln_pe.tl_m.mean
    );
    let t = &a.terminations;
    let settings = &summary.results.settings;
    println!(
        "terminations: stop {}, max_steps {}, fall {}, stuck {}, error {}; {:.1} episodes/min, {:.0}× real time; \
         results in {}",
        t.stop,
        t.max_steps,
        t.fall,
        t.stuck,
        summary.errors.total,
        summary.episodes_per_minute,
        summary.real_time_factor,
        summary.out.display()
    );
    println!(
        "VLN-CE nDTW against {}; falls checked {}; flash collisions {}",
        match summary.results.ndtw_reference {
            gaitgap::campaign::NdtwReference::GroundTruthLocations => "the ground-truth locations",
            gaitgap::campaign::NdtwReference::ReferencePath => "the reference path (no _gt file)",
        },
        describe_fall_check(settings.fall_check),
        settings.flash_collision.as_str()
    );
    println!("{}", summary.results.policy_time.describe());
    if let Some(warning) = error_warning(&summary.errors, a.episodes) {
        println!("{warning}");
    }
}

/// `--workers`, defaulting to one per core.
pub fn workers_arg(workers: Option<usize>) -> anyhow::Result<usize> {
    let workers = workers.unwrap_or_else(crate::sweep::default_workers);
    if workers == 0 {
        anyhow::bail!("--workers must be at least 1");
    }
    Ok(workers)
}

pub fn config_of(args: &EvalArgs) -> anyhow::Result<EvalConfig> {
    if !(args.success_distance.is_finite() && args.success_distance > 0.0) {
        anyhow::bail!(
            "--success-distance must be > 0 m, got {}",
            args.success_distance
        );
    }
    let policy = args.policy.choice()?;
    let workers = match (&policy.servers, args.workers) {
        (Some(servers), None) => servers.len(),
        _ => workers_arg(args.workers)?,
    };
    Ok(EvalConfig {
        robot: args.robot.clone(),
        mode: args.exec.mode(),
        policy: policy.kind,
        servers: policy.servers,
        factory: policy.factory,
        episodes: args.episodes.clone(),
        out: args.out.clone(),
        limit: args.limit,
        seed: args.seed,
        metrics: MetricsConfig {
            success_distance_m: args.success_distance,
            ..MetricsConfig::default()
        },
        max_actions: args.max_actions,
        flash_collision: args.run.flash_collision(),
        fall_check: args.run.fall_check(),
        record: args.log.record_config(false)?,
        workers,
        shard: args.shard.shard,
        reuse_sims: !args.fresh_sims,
    })
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let config = config_of(args)?;
    let paths = ProjectPaths::discover();
    let summary = evaluate(&paths, &config, &mut progress_printer(args.json))?;
    for rejected in &summary.rejected {
        eprintln!("gaitgap: skipped: {rejected}");
    }
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        let policy = config
            .servers
            .as_ref()
            .map_or(config.policy.as_str(), |s| s.config().protocol.as_str());
        let title = format!("{} / {} / {policy}", args.robot, config.mode.as_str());
        print_table(&title, &summary);
    }
    check_strict(args.run.strict, &summary.errors)
}
