//! The agents' paths in VLN-CE's inference (leaderboard) layout, so anyone can re-score a run with habitat-lab's
//! or InternNav's own metric code: `{episode_id: [{"position": [x, y, z], "heading": h, "stop": bool}, …]}`, one
//! state at the start and one after every action (STOP included, with `"stop": true`), positions in Habitat's
//! y-up frame at floor height, headings as VLN-CE's `heading_from_quaternion` gives them (radians in [0, 2π)).
//!
//! An episode that ended as an error has no path and is left out (`results.json` lists the errors).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use nalgebra::Point3;
use serde::Serialize;

use super::job::{JobKey, JobRecord};
use super::run_dir::{io, write_atomically_with, RunDir, RunDirError};
use crate::episode::TerminationReason;
use crate::episodes::convert::{habitat_heading_from_heading, position_yup_from_zup};

/// One agent state of an episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AgentState {
    /// Habitat y-up position [m].
    pub position: [f64; 3],
    /// Habitat heading [rad].
    pub heading: f64,
    /// Whether STOP has been called.
    pub stop: bool,
}

/// The states of one episode.
pub fn agent_states(record: &JobRecord) -> Vec<AgentState> {
    let episode = &record.episode;
    let stopped = episode.termination() == TerminationReason::Stop;
    let last = episode.agent_path.len().saturating_sub(1);
    episode
        .agent_path
        .iter()
        .enumerate()
        .map(|(i, pose)| AgentState {
            position: position_yup_from_zup(&Point3::new(pose.x_m, pose.y_m, episode.floor_z_m)),
            heading: habitat_heading_from_heading(pose.yaw_rad),
            stop: stopped && i == last,
        })
        .collect()
}

/// The episodes of one predictions file: episode id → the job whose path it holds, in file (key) order.
pub type PredictionGroup = BTreeMap<String, JobKey>;

/// The predictions files of a run and what each holds: `predictions.json` when it has one cell and one seed, else
/// one file per cell and seed, `predictions/<cell_id>/seed_<seed>.json`. Episodes that ended as an error have no
/// path and are left out; of two records of one episode id in a file the later one counts.
pub fn prediction_groups(records: &[&JobRecord], single: bool) -> Vec<(String, PredictionGroup)> {
    let mut groups: BTreeMap<(String, u64), PredictionGroup> = BTreeMap::new();
    for record in records {
        let group = if single {
            (String::new(), 0)
        } else {
            (record.cell_id.clone(), record.seed)
        };
        let group = groups.entry(group).or_default();
        if record.episode.failure().is_none() {
            group.insert(record.episode.episode_id.clone(), record.key());
        }
    }
    if single {
        let all = groups.into_values().next().unwrap_or_default();
        return vec![("predictions.json".to_string(), all)];
    }
    groups
        .into_iter()
        .map(|((cell, seed), group)| (format!("predictions/{cell}/seed_{seed}.json"), group))
        .collect()
}

/// Writes the predictions file `path` of `group` (atomically, creating its folder), streaming each episode's path
/// from the run directory's log: `{episode_id: [state, …], …}`, pretty-printed, ids in order.
pub fn write_predictions(
    finished: &RunDir,
    path: &Path,
    group: &PredictionGroup,
) -> Result<(), RunDirError> {
    use serde::ser::{SerializeMap, Serializer};
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    write_atomically_with(path, |out, tmp| {
        let failed = |e: serde_json::Error| io(tmp)(std::io::Error::from(e));
        let mut json = serde_json::Serializer::pretty(&mut *out);
        let mut map = json.serialize_map(Some(group.len())).map_err(failed)?;
        for (episode_id, key) in group {
            let Some(record) = finished.finished_job(key)? else {
                continue;
            };
            // Through a JSON value, as the file has always been written (fields in key order).
            let states = serde_json::to_value(agent_states(&record)).map_err(failed)?;
            map.serialize_entry(episode_id, &states).map_err(failed)?;
        }
        map.end().map_err(failed)?;
        out.write_all(b"\n").map_err(io(tmp))
    })
}
