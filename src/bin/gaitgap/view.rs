//! `gaitgap view`: open episode logs in Rerun with a ready layout, or write `.rrd` files with `--save`.
//!
//! Rerun draws no line for any MCAP schema, so the logs are converted by the Rerun SDK in the project's Python
//! environment (`python_bridge/gaitgap_view`), which adds the trajectory and reference path as lines and a
//! blueprint, then either spawns the viewer or saves the recording.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context};
use gaitgap::paths::ProjectPaths;

/// Options of `gaitgap view`.
#[derive(clap::Args)]
pub struct ViewArgs {
    /// An episode log (`.mcap`) or a run folder (every `.mcap` below it: `OUT/mcap/*.mcap`, demo sub-folders).
    pub input: PathBuf,
    /// Only the episode with this id (a run folder holds one file per episode).
    #[arg(long)]
    pub episode: Option<String>,
    /// Write the recording instead of opening the viewer: a `.rrd` file for one log, a folder for several.
    #[arg(long, value_name = "PATH")]
    pub save: Option<PathBuf>,
    /// Read logs without a summary (the running episode of a killed run).
    #[arg(long)]
    pub recover: bool,
}

fn mcap_files_below(dir: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("reading the folder {}", dir.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.is_dir() {
            mcap_files_below(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "mcap") {
            out.push(path);
        }
    }
    Ok(())
}

/// The logs `args` selects, sorted.
fn selected_files(args: &ViewArgs) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    if args.input.is_dir() {
        mcap_files_below(&args.input, &mut files)?;
        files.sort();
        if files.is_empty() {
            bail!(
                "{} holds no .mcap files; run `gaitgap eval … --log --out {}` first",
                args.input.display(),
                args.input.display()
            );
        }
    } else if args.input.is_file() {
        files.push(args.input.clone());
    } else {
        bail!("{}: no such file or folder", args.input.display());
    }
    if let Some(id) = &args.episode {
        let stem = format!("episode_{id}");
        files.retain(|f| f.file_stem().is_some_and(|s| s.to_string_lossy() == stem));
        if files.is_empty() {
            bail!("no log of episode `{id}` under {}", args.input.display());
        }
    }
    Ok(files)
}

pub fn run(args: &ViewArgs) -> anyhow::Result<()> {
    let paths = ProjectPaths::discover();
    let files = selected_files(args)?;
    if !paths.python.exists() {
        bail!(
            "{} is missing: run `./gaitgap setup` (it installs the pinned rerun-sdk)",
            paths.python.display()
        );
    }
    let mut command = Command::new(&paths.python);
    command
        .arg("-m")
        .arg("gaitgap_view")
        .env("PYTHONPATH", paths.sim_package_dir());
    if let Some(save) = &args.save {
        command.arg("--save").arg(save);
    }
    if args.recover {
        command.arg("--recover");
    }
    command.args(&files);
    let status = command
        .status()
        .with_context(|| format!("starting {}", paths.python.display()))?;
    if !status.success() {
        bail!("the Rerun conversion failed ({status}); its message is above");
    }
    Ok(())
}
