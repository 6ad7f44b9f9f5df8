//! `gaitgap log check|recover`: validate episode logs, and restore the log of a killed run.

use std::path::PathBuf;

use anyhow::{bail, Context};
use gaitgap::log::{recover_file, validate_file};

/// Episode-log tools.
#[derive(clap::Subcommand)]
pub enum LogCommand {
    /// Read every message of each file with chunk CRCs checked; print messages per topic and the metadata.
    Check {
        /// MCAP files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print one JSON object per file.
        #[arg(long)]
        json: bool,
    },
    /// Copy every intact chunk and metadata record of a killed run's file into a new, complete file.
    Recover {
        /// The damaged file.
        file: PathBuf,
        /// Where to write the restored file (default: FILE with `.recovered.mcap`).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

pub fn run(command: &LogCommand) -> anyhow::Result<()> {
    match command {
        LogCommand::Check { files, json } => {
            let mut failed = 0;
            for file in files {
                match validate_file(file) {
                    Ok(report) if *json => {
                        let topics: serde_json::Map<String, serde_json::Value> = report
                            .topics
                            .iter()
                            .map(|(topic, t)| {
                                (
                                    topic.clone(),
                                    serde_json::json!({
                                        "schema": t.schema_name, "messages": t.messages
                                    }),
                                )
                            })
                            .collect();
                        println!(
                            "{}",
                            serde_json::json!({
                                "file": file, "valid": true, "messages": report.messages,
                                "topics": topics, "metadata": report.metadata,
                            })
                        );
                    }
                    Ok(report) => {
                        println!("{}: valid, {} messages", file.display(), report.messages);
                        for (topic, t) in &report.topics {
                            println!("  {topic:<22} {:>7}  {}", t.messages, t.schema_name);
                        }
                    }
                    Err(e) => {
                        failed += 1;
                        eprintln!(
                            "gaitgap: {e}\n  (a log of a killed run? `gaitgap log recover {}`)",
                            file.display()
                        );
                    }
                }
            }
            if failed > 0 {
                bail!("{failed} of {} files failed validation", files.len());
            }
            Ok(())
        }
        LogCommand::Recover { file, output } => {
            let output = output
                .clone()
                .unwrap_or_else(|| file.with_extension("recovered.mcap"));
            let recovered = recover_file(file, &output)
                .with_context(|| format!("recovering {}", file.display()))?;
            println!(
                "{} -> {}: {} messages kept ({}), metadata {:?}",
                file.display(),
                output.display(),
                recovered.messages,
                recovered
                    .per_topic
                    .iter()
                    .map(|(t, n)| format!("{t} {n}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                recovered.metadata
            );
            match &recovered.damage {
                Some(damage) => println!("  the source ended in damage: {damage}"),
                None => println!("  the source was intact"),
            }
            Ok(())
        }
    }
}
