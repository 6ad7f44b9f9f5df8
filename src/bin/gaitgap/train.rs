//! `gaitgap train --config FILE [--pilotloop ROUNDS]`.

use std::io::IsTerminal;
use std::path::PathBuf;

use gaitgap::paths::ProjectPaths;
use gaitgap::train::{run, StepReport, TrainConfig};

/// Options of `gaitgap train`.
#[derive(clap::Args, Clone)]
pub struct TrainArgs {
    /// The recipe (TOML; see docs/latentpilot.md).
    #[arg(long)]
    pub config: PathBuf,
    /// PilotLoop rounds after the imitation bootstrap (needs the [pilotloop] table).
    #[arg(long, default_value_t = 0)]
    pub pilotloop: usize,
}

fn printer() -> impl FnMut(&StepReport) {
    let tty = std::io::stderr().is_terminal();
    move |r: &StepReport| {
        // Off a terminal, a line every tenth of an epoch instead of one per step.
        let tenth = (r.steps / 10).max(1);
        if !tty && !r.step.is_multiple_of(tenth) && r.step != r.steps {
            return;
        }
        let per_step = r.elapsed_s / r.step.max(1) as f64;
        let eta = per_step * (r.steps - r.step) as f64;
        let width = 24;
        let filled = width * r.step / r.steps.max(1);
        let line = format!(
            "{} epoch {}/{} [{}{}] {}/{} L_act {:.4} L_pil {:.4} ETA {:.0} s",
            r.stage,
            r.epoch + 1,
            r.epochs,
            "#".repeat(filled),
            "-".repeat(width - filled),
            r.step,
            r.steps,
            r.action_loss,
            r.pilot_loss,
            eta
        );
        if tty {
            eprint!("\r\x1b[2K{line}");
            if r.step == r.steps {
                eprintln!();
            }
        } else {
            eprintln!("{line}");
        }
    }
}

pub fn run_train(args: &TrainArgs) -> anyhow::Result<()> {
    let config = TrainConfig::load(&args.config)?;
    let report = run(
        &ProjectPaths::discover(),
        &config,
        args.pilotloop,
        &mut printer(),
    )?;
    println!(
        "model {} ({} parameters), {:.0} s",
        report.model.display(),
        report.parameters,
        report.wall_s
    );
    println!("stage | decisions | train acc | val acc | eval SR [95% CI] | SPL | NE m | ms/act");
    for s in &report.stages {
        let eval = s.eval.as_ref().map_or_else(
            || "-".to_string(),
            |e| {
                format!(
                    "{:.1} [{:.1}, {:.1}] | {:.1} | {:.2} | {:.1}",
                    e.sr, e.sr_ci95[0], e.sr_ci95[1], e.spl, e.ne_m, e.ms_per_action
                )
            },
        );
        println!(
            "{} | {} | {:.3} | {} | {}",
            s.stage,
            s.decisions,
            s.train_accuracy,
            s.val_accuracy.map_or("-".into(), |a| format!("{a:.3}")),
            eval
        );
    }
    Ok(())
}
