//! The reports of a run directory, all built from the finished jobs alone (so a resumed, sharded or merged run
//! writes the same bytes as an uninterrupted one): `episodes.csv` (one row per job), `cells.csv` (one row per cell)
//! and the typed [`RunSummary`] serialised to `results.json`. Only `this_run` holds timings.
//!
//! Error episodes enter no mean: each cell's aggregate is over the episodes that ran to an end, and the errors are
//! counted by kind beside it.

use std::collections::BTreeMap;

use serde::Serialize;

use super::episode_set::NdtwReference;
use super::job::JobRecord;
use super::spec::{Cell, JobSettings};
use crate::episode::FailureKind;
use crate::metrics::{Aggregate, EpisodeMetrics, Interval, MeanSummary, RateSummary};

/// Episodes that ended as an error, by kind.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ErrorCounts {
    /// All of them.
    pub total: usize,
    /// By kind (only kinds that occurred).
    pub by_kind: BTreeMap<FailureKind, usize>,
}

impl ErrorCounts {
    /// Counts the failures among `records`.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a JobRecord>) -> ErrorCounts {
        let mut counts = ErrorCounts::default();
        for failure in records.into_iter().filter_map(|r| r.episode.failure()) {
            counts.total += 1;
            *counts.by_kind.entry(failure.kind).or_default() += 1;
        }
        counts
    }

    /// `scene 2, refused 1` (empty when there are none).
    pub fn describe(&self) -> String {
        self.by_kind
            .iter()
            .map(|(kind, n)| format!("{kind} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// One cell's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellSummary {
    /// Cell id.
    pub id: String,
    /// Robot.
    pub robot: String,
    /// Swept values by parameter name.
    pub values: BTreeMap<String, f64>,
    /// Jobs finished (episodes × seeds), errors included.
    pub runs: usize,
    /// Of which ran to an end: the denominator of every rate and mean in `aggregate`.
    pub ran: usize,
    /// Of which ended as an error, by kind.
    pub errors: ErrorCounts,
    /// Of which needed a retry on a fresh sim.
    pub retried: usize,
    /// Every metric of both variants over the episodes that ran, with 95 % intervals.
    pub aggregate: Aggregate,
}

impl CellSummary {
    /// The summary of `cell` over its `records` (already filtered to the cell and sorted).
    pub fn of(cell: &Cell, records: &[&JobRecord]) -> CellSummary {
        let metrics: Vec<EpisodeMetrics> = records
            .iter()
            .filter_map(|r| r.episode.metrics().cloned())
            .collect();
        CellSummary {
            id: cell.id.clone(),
            robot: cell.robot.clone(),
            values: cell.values.clone(),
            runs: records.len(),
            ran: metrics.len(),
            errors: ErrorCounts::of(records.iter().copied()),
            retried: records.iter().filter(|r| r.attempts > 1).count(),
            aggregate: Aggregate::from_episodes(&metrics),
        }
    }
}

/// The software that produced a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Versions {
    /// gaitgap's version.
    pub gaitgap: &'static str,
    /// The bridge's wire protocol version.
    pub bridge_protocol: u32,
    /// The MuJoCo version the first episode that reached a sim reported.
    pub mujoco: String,
}

impl Versions {
    /// The versions of this build, with MuJoCo's from the first record that has one.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a JobRecord>) -> Versions {
        Versions {
            gaitgap: env!("CARGO_PKG_VERSION"),
            bridge_protocol: crate::bridge::wire::PROTOCOL_VERSION,
            mujoco: records
                .into_iter()
                .map(|r| r.episode.mujoco_version.as_str())
                .find(|v| !v.is_empty())
                .unwrap_or("unknown (no episode reached the sim)")
                .to_string(),
        }
    }
}

/// This run's timings (the only part of `results.json` that differs between runs of one configuration).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct ThisRun {
    /// Jobs run by this run.
    pub jobs_run: usize,
    /// Jobs kept from earlier runs into the folder.
    pub jobs_kept: usize,
    /// Jobs of this run retried on a fresh sim.
    pub jobs_retried: usize,
    /// Sims started by this run (the other jobs reused their worker's sim; older files lack it: 0).
    #[serde(default)]
    pub sims_started: usize,
    /// Parallel sim/controller pairs.
    pub workers: usize,
    /// Wall time [s].
    pub wall_time_s: f64,
    /// Jobs per minute of wall time.
    pub episodes_per_minute: f64,
    /// Sim time of the jobs run / wall time.
    pub real_time_factor: f64,
}

/// `results.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// The configuration as given (the run directory's identity).
    pub config: serde_json::Value,
    /// The software.
    pub versions: Versions,
    /// The episode file.
    pub episodes_file: String,
    /// Episodes in the file, valid or not.
    pub episodes_in_file: usize,
    /// Episodes evaluated per cell and seed.
    pub episodes_evaluated: usize,
    /// Episodes refused at load time, with the reason.
    pub rejected_episodes: Vec<String>,
    /// Jobs: cells × episodes × seeds.
    pub jobs: usize,
    /// How every job ran (execution, policy, cap, metric thresholds, flash collisions, fall checks).
    pub settings: JobSettings,
    /// What VLN-CE's nDTW and SDTW were computed against.
    pub ndtw_reference: NdtwReference,
    /// What each metric variant means.
    pub metric_variants: BTreeMap<&'static str, &'static str>,
    /// Error episodes over all cells, by kind (none of them enters a mean).
    pub errors: ErrorCounts,
    /// Per cell: runs, errors, and every metric over the episodes that ran.
    pub cells: Vec<CellSummary>,
    /// T/Act over every decision of the finished episodes (wall time, apart from sim time).
    pub policy_time: super::PolicyTime,
    /// This run's timings.
    pub this_run: ThisRun,
}

/// What the metric names mean, for readers of `results.json`.
pub fn metric_variants() -> BTreeMap<&'static str, &'static str> {
    [
        (
            "vln_ce",
            "habitat / VLN-CE: geodesic NE, success needs STOP, DTW nDTW, TL per action, steps count STOP",
        ),
        (
            "vln_pe",
            "VLN-PE: Euclidean xy NE, success at termination, OS from the start on, nearest-point nDTW with the \
             success distance as width, TL per control tick",
        ),
        (
            "fall_rate, stuck_rate",
            "VLN-PE FR and StR over the episodes that ran",
        ),
        ("intervals", "95 %: Wilson for rates, Student t for means"),
        (
            "errors",
            "episodes that could not run or finish, by kind; they have no metrics and enter no mean",
        ),
    ]
    .into()
}

/// Columns of `episodes.csv`. `vlnce_*` are the VLN-CE / habitat definitions, `vlnpe_*` VLN-PE's; an error row has
/// its kind in `error_kind` and no metrics.
pub const EPISODES_CSV_HEADER: &str = "cell_id,seed,episode_id,trajectory_id,scene_id,termination,termination_detail,\
error_kind,actions,control_ticks,vlnce_ne_m,vlnce_success,vlnce_oracle_success,vlnce_spl,vlnce_ndtw,vlnce_sdtw,vlnce_tl_m,\
vlnpe_ne_m,vlnpe_success,vlnpe_oracle_success,vlnpe_spl,vlnpe_ndtw,vlnpe_tl_m,fall,stuck,sim_time_s,wall_time_s";

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn episode_row(record: &JobRecord) -> String {
    let e = &record.episode;
    let termination = e.termination();
    let b = |v: bool| if v { "1" } else { "0" }.to_string();
    let f4 = |v: f64| format!("{v:.4}");
    let metrics: Vec<String> = match e.metrics() {
        Some(m) => {
            let (ce, pe) = (&m.vln_ce, &m.vln_pe);
            vec![
                ce.ne_m.map(f4).unwrap_or_default(),
                b(ce.success),
                b(ce.oracle_success),
                f4(ce.spl),
                f4(ce.ndtw),
                f4(ce.sdtw),
                f4(ce.tl_m),
                f4(pe.ne_m),
                b(pe.success),
                b(pe.oracle_success),
                f4(pe.spl),
                f4(pe.ndtw),
                f4(pe.tl_m),
                b(termination.is_fall()),
                b(termination.is_stuck()),
            ]
        }
        None => vec![String::new(); 15],
    };
    let detail = match e.failure() {
        Some(failure) => failure.message.clone(),
        None => termination.to_string(),
    };
    let mut row = vec![
        csv_field(&record.cell_id),
        record.seed.to_string(),
        csv_field(&e.episode_id),
        csv_field(&e.trajectory_id),
        csv_field(&e.scene_id),
        termination.as_str().to_string(),
        csv_field(&detail),
        e.failure().map(|f| f.kind.to_string()).unwrap_or_default(),
        e.actions.to_string(),
        e.control_ticks.to_string(),
    ];
    row.extend(metrics);
    row.push(format!("{:.3}", e.sim_time_s));
    row.push(format!("{:.3}", e.wall_time_s));
    row.join(",")
}

/// `episodes.csv` of `records` (in the order given).
pub fn episodes_csv(records: &[&JobRecord]) -> String {
    let mut text = String::from(EPISODES_CSV_HEADER);
    text.push('\n');
    for record in records {
        text.push_str(&episode_row(record));
        text.push('\n');
    }
    text
}

fn rate(r: &RateSummary) -> [String; 3] {
    [r.rate, r.ci95.low, r.ci95.high].map(|v| format!("{v:.4}"))
}

fn mean(m: &MeanSummary) -> [String; 3] {
    let (low, high) = m
        .ci95
        .map(|Interval { low, high }| (format!("{low:.4}"), format!("{high:.4}")))
        .unwrap_or_default();
    [format!("{:.4}", m.mean), low, high]
}

/// `cells.csv`: identification, counts, then each metric with its 95 % interval (`_low`, `_high`).
pub fn cells_csv(parameters: &[String], cells: &[CellSummary]) -> String {
    let metrics = [
        "sr",
        "fr",
        "str",
        "os",
        "ne_m",
        "spl",
        "ndtw",
        "vlnce_sr",
        "vlnce_spl",
        "vlnce_ne_m",
    ];
    let mut header = vec!["cell_id".to_string(), "robot".to_string()];
    header.extend(parameters.iter().cloned());
    header.extend(["runs", "ran", "errors", "retried"].map(String::from));
    for m in metrics {
        header.extend([m.to_string(), format!("{m}_low"), format!("{m}_high")]);
    }
    let mut text = header.join(",") + "\n";
    for c in cells {
        let a = &c.aggregate;
        let mut row = vec![csv_field(&c.id), c.robot.clone()];
        row.extend(
            parameters
                .iter()
                .map(|p| c.values.get(p).map(|v| v.to_string()).unwrap_or_default()),
        );
        row.extend([c.runs, c.ran, c.errors.total, c.retried].map(|v| v.to_string()));
        for cols in [
            rate(&a.vln_pe.sr),
            rate(&a.fall_rate),
            rate(&a.stuck_rate),
            rate(&a.vln_pe.os),
            mean(&a.vln_pe.ne_m),
            mean(&a.vln_pe.spl),
            mean(&a.vln_pe.ndtw),
            rate(&a.vln_ce.sr),
            mean(&a.vln_ce.spl),
            mean(&a.vln_ce.ne_m),
        ] {
            row.extend(cols);
        }
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}
