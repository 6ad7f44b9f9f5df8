//! Writing every report of a run directory from its finished jobs: `episodes.csv`, `cells.csv`, the predictions
//! and `results.json`. A run, a resumed run, a shard and a merge of shards all write through here, over the jobs
//! they cover in report order, so equal records give equal bytes (`this_run` apart).
//!
//! The records are read back from the run directory's resume log: the summaries keep each one without its path
//! (under 1 kB), and the predictions, which need the paths, stream each file from the log to disk.

use std::path::Path;

use super::episode_set::EpisodeSet;
use super::job::JobRecord;
use super::job_list::ListedJob;
use super::predictions::{prediction_groups, write_predictions};
use super::run_dir::{write_report, RunDir};
use super::spec::Campaign;
use super::summary::{
    cells_csv, episodes_csv, metric_variants, CellSummary, ErrorCounts, RunSummary, ThisRun,
    Versions,
};
use super::CampaignError;

/// Whether files are named by episode alone (one cell and one seed): `predictions.json`, `mcap/<episode>.mcap`.
pub fn is_single(campaign: &Campaign) -> bool {
    campaign.cells.len() == 1 && campaign.seeds.len() == 1
}

/// Writes every report of `campaign` into `out` from the records of `finished` that belong to `jobs` (in `jobs`'
/// order), and returns `results.json`'s contents.
pub fn write_reports(
    campaign: &Campaign,
    set: &EpisodeSet,
    out: &Path,
    jobs: &[ListedJob],
    finished: &RunDir,
    this_run: ThisRun,
) -> Result<RunSummary, CampaignError> {
    let mut pathless = Vec::new();
    for job in jobs {
        if let Some(mut record) = finished.finished_job(&job.key)? {
            record.episode.agent_path = Vec::new();
            pathless.push(record);
        }
    }
    let records: Vec<&JobRecord> = pathless.iter().collect();
    let cells: Vec<CellSummary> = campaign
        .cells
        .iter()
        .map(|cell| {
            let of_cell: Vec<&JobRecord> = records
                .iter()
                .copied()
                .filter(|r| r.cell_id == cell.id)
                .collect();
            CellSummary::of(cell, &of_cell)
        })
        .collect();
    let summary = RunSummary {
        config: campaign.run_identity()?,
        versions: Versions::of(records.iter().copied()),
        episodes_file: campaign.episodes_file.to_string_lossy().into_owned(),
        episodes_in_file: set.in_file,
        episodes_evaluated: set.entries.len(),
        rejected_episodes: set.rejected.clone(),
        jobs: jobs.len(),
        settings: campaign.settings,
        ndtw_reference: set.ndtw_reference,
        metric_variants: metric_variants(),
        errors: ErrorCounts::of(records.iter().copied()),
        cells,
        policy_time: super::PolicyTime::of(records.iter().copied()),
        this_run,
    };
    write_report(out, "episodes.csv", episodes_csv(&records).as_bytes())?;
    write_report(
        out,
        "cells.csv",
        cells_csv(&campaign.parameters, &summary.cells).as_bytes(),
    )?;
    for (name, keys) in prediction_groups(&records, is_single(campaign)) {
        write_predictions(finished, &out.join(name), &keys)?;
    }
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n";
    write_report(out, "results.json", text.as_bytes())?;
    Ok(summary)
}
