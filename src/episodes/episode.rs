//! [`Episode`]: one navigation episode in gaitgap's z-up world, with its on-disk record kept for writing back.

use nalgebra::{Point3, UnitQuaternion};
use serde_json::Map;

use super::convert::{
    heading_from_rotation_zup, position_yup_from_zup, position_zup_from_yup,
    rotation_yup_from_heading, rotation_zup_from_yup,
};
use super::error::{FieldIssue, GeneratedEpisodeError};
use super::format::{EpisodeRecord, GoalRecord, InfoRecord, InstructionRecord, RecordId};
use super::validate::check_record;

/// One episode, z-up (MuJoCo world: `+z` up), read from a file or built by [`Episode::new_generated`].
///
/// Read-only: the z-up fields are derived from [`Episode::record`], which is what [`super::save`] writes, so the two
/// can never disagree and unknown keys survive.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    id: String,
    start_position: Point3<f64>,
    world_from_start_agent: UnitQuaternion<f64>,
    goal_position: Point3<f64>,
    goal_radius: f64,
    reference_path: Vec<Point3<f64>>,
    record: EpisodeRecord,
}

impl Episode {
    /// Convert a record (Habitat y-up) to z-up after [`check_record`]; the record is kept as is.
    pub fn from_record(record: EpisodeRecord) -> Result<Self, Vec<FieldIssue>> {
        let issues = check_record(&record);
        let Some(goal) = record.goals.first().filter(|_| issues.is_empty()) else {
            return Err(issues);
        };
        Ok(Self {
            id: record.episode_id.to_string(),
            start_position: position_zup_from_yup(record.start_position),
            world_from_start_agent: rotation_zup_from_yup(record.start_rotation),
            goal_position: position_zup_from_yup(goal.position),
            goal_radius: goal.radius,
            reference_path: record
                .reference_path
                .iter()
                .map(|p| position_zup_from_yup(*p))
                .collect(),
            record,
        })
    }

    /// Build a new episode from z-up data (for an episode generator). Ids are written as JSON integers; the start
    /// orientation is upright with robot heading `start_yaw` [rad] (see [`super::convert`]); `goal` gets success
    /// radius `radius` [m]; `reference_path` [m] runs start to goal; `tokens` index an `instruction_vocab`
    /// (see [`super::build_instruction_vocab`]); `geodesic_distance` [m] is the shortest path length.
    #[allow(clippy::too_many_arguments)]
    pub fn new_generated(
        id: u64,
        trajectory_id: u64,
        scene_id: impl Into<String>,
        start: Point3<f64>,
        start_yaw: f64,
        goal: Point3<f64>,
        radius: f64,
        reference_path: Vec<Point3<f64>>,
        instruction_text: impl Into<String>,
        tokens: Vec<u64>,
        geodesic_distance: f64,
    ) -> Result<Self, GeneratedEpisodeError> {
        let record = EpisodeRecord {
            episode_id: RecordId::Int(id),
            trajectory_id: RecordId::Int(trajectory_id),
            scene_id: scene_id.into(),
            start_position: position_yup_from_zup(&start),
            start_rotation: rotation_yup_from_heading(start_yaw),
            info: InfoRecord {
                geodesic_distance,
                extra: Map::new(),
            },
            goals: vec![GoalRecord {
                position: position_yup_from_zup(&goal),
                radius,
                extra: Map::new(),
            }],
            reference_path: reference_path.iter().map(position_yup_from_zup).collect(),
            instruction: InstructionRecord {
                instruction_text: instruction_text.into(),
                instruction_tokens: Some(tokens),
                extra: Map::new(),
            },
            extra: Map::new(),
        };
        Self::from_record(record).map_err(|issues| GeneratedEpisodeError {
            episode_id: id,
            issues,
        })
    }

    /// The same episode under the integer id `id` (in its record too, so it is written with it).
    pub fn renumbered(mut self, id: u64) -> Episode {
        self.record.episode_id = RecordId::Int(id);
        self.id = id.to_string();
        self
    }

    /// `episode_id` as text (`17`, or a string id without quotes).
    pub fn id(&self) -> &str {
        &self.id
    }

    /// `trajectory_id` as on disk.
    pub fn trajectory_id(&self) -> &RecordId {
        &self.record.trajectory_id
    }

    /// `scene_id`, e.g. `"mp3d/2azQ1b91cZZ/2azQ1b91cZZ.glb"`.
    pub fn scene_id(&self) -> &str {
        &self.record.scene_id
    }

    /// Start position, z-up world [m] (Habitat's agent origin, on the floor).
    pub fn start_position(&self) -> Point3<f64> {
        self.start_position
    }

    /// Start orientation `world_from_agent`, z-up; the agent frame looks along its `+y` (Habitat's `−z`).
    pub fn world_from_start_agent(&self) -> UnitQuaternion<f64> {
        self.world_from_start_agent
    }

    /// Robot start heading [rad, in (−π, π]]: yaw of the base's `+x` about world `+z`, i.e. the agent orientation's
    /// yaw + π/2 (see [`super::convert`]).
    pub fn start_yaw(&self) -> f64 {
        heading_from_rotation_zup(&self.world_from_start_agent)
    }

    /// Position of the first goal, z-up world [m].
    pub fn goal_position(&self) -> Point3<f64> {
        self.goal_position
    }

    /// Success radius of the first goal [m].
    pub fn goal_radius(&self) -> f64 {
        self.goal_radius
    }

    /// Reference path, z-up world [m].
    pub fn reference_path(&self) -> &[Point3<f64>] {
        &self.reference_path
    }

    /// `instruction.instruction_text`.
    pub fn instruction_text(&self) -> &str {
        &self.record.instruction.instruction_text
    }

    /// `instruction.instruction_tokens` (empty when the file has none, as in RxR-CE).
    pub fn instruction_tokens(&self) -> &[u64] {
        self.record
            .instruction
            .instruction_tokens
            .as_deref()
            .unwrap_or_default()
    }

    /// `info.geodesic_distance` [m].
    pub fn geodesic_distance(&self) -> f64 {
        self.record.info.geodesic_distance
    }

    /// The on-disk record (Habitat y-up), including unknown keys.
    pub fn record(&self) -> &EpisodeRecord {
        &self.record
    }

    /// The on-disk record, by value.
    pub fn into_record(self) -> EpisodeRecord {
        self.record
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn generated(radius: f64) -> Result<Episode, GeneratedEpisodeError> {
        Episode::new_generated(
            7,
            3,
            "gaitgap/office_a",
            Point3::new(1.0, 2.0, 0.0),
            0.4,
            Point3::new(5.0, -1.0, 0.0),
            radius,
            vec![Point3::new(1.0, 2.0, 0.0), Point3::new(5.0, -1.0, 0.0)],
            "walk to the door",
            vec![3, 4, 2, 1],
            5.0,
        )
    }

    #[test]
    fn generated_episode_keeps_its_z_up_data() {
        let episode = generated(3.0).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(episode.id(), "7");
        assert_eq!(episode.start_position(), Point3::new(1.0, 2.0, 0.0));
        assert_eq!(episode.goal_position(), Point3::new(5.0, -1.0, 0.0));
        assert!((episode.start_yaw() - 0.4).abs() < 1e-12);
        assert_eq!(episode.record().start_position, [1.0, 0.0, -2.0]);
        assert_eq!(episode.instruction_tokens(), [3, 4, 2, 1]);
    }

    #[test]
    fn generated_episode_with_negative_radius_is_refused() {
        let error = generated(-1.0)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            error.starts_with("generated episode 7: field `goals[0].radius`"),
            "{error}"
        );
    }

    #[test]
    fn identity_rotation_record_faces_plus_y() {
        let episode = generated(3.0).unwrap_or_else(|e| panic!("{e}"));
        let mut record = episode.into_record();
        record.start_rotation = [0.0, 0.0, 0.0, 1.0];
        let episode = Episode::from_record(record).unwrap_or_else(|e| panic!("{e:?}"));
        assert!((episode.start_yaw() - FRAC_PI_2).abs() < 1e-15);
    }
}
