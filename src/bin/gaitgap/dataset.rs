//! `gaitgap dataset collect`: oracle demonstrations with the frames the policy would see, for training.

use std::path::PathBuf;

use gaitgap::dataset::{collect, CollectConfig};
use gaitgap::paths::ProjectPaths;

use crate::walk::ExecArg;

#[derive(clap::Subcommand)]
pub enum DatasetCommand {
    /// Run the oracle on an episode file and record, per decision, the RGB frame, the expert action and the
    /// pose (safetensors shards + dataset.json). One split per call: give each split its own scene folder.
    Collect {
        /// Folder of the split's scenes (every episode's scene must be in it).
        #[arg(long)]
        scenes: Option<PathBuf>,
        /// Episode file (R2R-CE layout).
        #[arg(long)]
        episodes: PathBuf,
        /// Output folder (must not hold a dataset yet).
        #[arg(long)]
        out: PathBuf,
        /// Robot whose camera renders.
        #[arg(long, default_value = "h1")]
        robot: String,
        /// How actions are executed.
        #[arg(long = "exec", value_enum, default_value_t = ExecArg::Flash)]
        exec: ExecArg,
        /// Side of the square frames [px].
        #[arg(long, default_value_t = 64)]
        image_size: u32,
        /// Horizontal field of view [deg].
        #[arg(long, default_value_t = 90.0)]
        hfov: f64,
        /// Record each frame's depth too (depth codes in 4 cm steps), for a model trained with `depth = true`.
        #[arg(long)]
        depth: bool,
        /// Only the first N episodes.
        #[arg(long)]
        limit: Option<usize>,
        /// Parallel sims (default: one per core).
        #[arg(long)]
        workers: Option<usize>,
    },
}

pub fn run(command: &DatasetCommand) -> anyhow::Result<()> {
    let DatasetCommand::Collect {
        scenes,
        episodes,
        out,
        robot,
        exec,
        image_size,
        hfov,
        depth,
        limit,
        workers,
    } = command;
    let config = CollectConfig {
        scenes: scenes.clone(),
        robot: robot.clone(),
        exec: exec.mode(),
        image_size: *image_size,
        hfov_deg: *hfov,
        depth: *depth,
        limit: *limit,
        workers: crate::eval::workers_arg(*workers)?,
        ..CollectConfig::new(episodes.clone(), out.clone())
    };
    let bar = crate::progress::ProgressBar::new(false);
    let collected = collect(&ProjectPaths::discover(), &config, &mut |p| {
        bar.show(p.done, p.total, p.run_now, p.elapsed_s, "")
    })?;
    let index = &collected.index;
    let bytes: u64 = std::fs::read_dir(out)?
        .filter_map(Result::ok)
        .filter(|e| e.path().extension().is_some_and(|x| x == "safetensors"))
        .filter_map(|e| e.metadata().ok())
        .map(|m| m.len())
        .sum();
    println!(
        "recorded {} episodes, {} decisions ({:.1} MB) into {} (oracle SR {:.1} % on {} episodes; {:.0} episodes/min)",
        index.episodes.len(),
        index.decisions,
        bytes as f64 / 1e6,
        out.display(),
        100.0 * collected.eval.aggregate.vln_ce.sr.rate,
        collected.eval.aggregate.episodes,
        collected.eval.episodes_per_minute
    );
    Ok(())
}
