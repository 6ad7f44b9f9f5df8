//! The episodes a campaign runs, prepared once before any worker starts: the valid episodes of the file (up to the
//! limit), each one's scene on disk, one shared navigation planner per robot and scene (built or read from the
//! on-disk cache), VLN-CE's ground-truth paths when the file has them, and per robot and episode the verdict
//! whether it can run at all (start in free space, goal reachable).
//!
//! Flash runs also get each robot's *body* grid per scene: obstacles inflated by the footprint alone, without the
//! planning margin. Collisions of teleports are checked on it, so the oracle (which plans with the margin) keeps
//! its few centimetres of heading error clear of walls, as a physical body of that footprint would.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Point2, Point3};
use serde::Serialize;

use super::scene_resolver::resolve_scene;
use super::CampaignError;
use crate::episode::{EpisodeFailure, FailureKind};
use crate::episodes::{self, Episode};
use crate::nav::{grid_for_scene, GridPlanner, NavConfig, OccupancyGrid};
use crate::paths::ProjectPaths;
use crate::profile::RobotProfile;

/// What VLN-CE's nDTW and SDTW were computed against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NdtwReference {
    /// The ground-truth `locations` of `{split}_gt.json.gz` beside the episode file (VLN-CE's NDTW measure).
    GroundTruthLocations,
    /// The episodes' `reference_path` (no ground-truth file beside the episode file).
    ReferencePath,
}

/// One episode of the set.
#[derive(Clone, Debug)]
pub struct EpisodeEntry {
    /// Index of the episode among the file's valid episodes.
    pub index: usize,
    /// The episode.
    pub episode: Episode,
    /// Its scene's MJCF, or why there is none.
    pub scene: Result<PathBuf, EpisodeFailure>,
    /// Its ground-truth locations (z-up), when the file has a ground-truth file.
    pub ground_truth: Option<Vec<Point3<f64>>>,
}

/// The prepared episodes of a campaign.
#[derive(Debug)]
pub struct EpisodeSet {
    /// The episode file.
    pub file: PathBuf,
    /// The episodes, in file order, up to the limit.
    pub entries: Vec<EpisodeEntry>,
    /// Episodes in the file, valid or not.
    pub in_file: usize,
    /// Episodes refused at load time, with the reason (file, index, field).
    pub rejected: Vec<String>,
    /// What VLN-CE's nDTW compares with.
    pub ndtw_reference: NdtwReference,
    planners: BTreeMap<(String, PathBuf), Result<Arc<GridPlanner>, EpisodeFailure>>,
    bodies: BTreeMap<(String, PathBuf), Result<Arc<OccupancyGrid>, EpisodeFailure>>,
    verdicts: BTreeMap<(String, usize), Result<(), EpisodeFailure>>,
}

/// A grid of `scene` for `nav`, or a `scene` failure naming it.
fn grid_of(
    paths: &ProjectPaths,
    scene: &Path,
    nav: &NavConfig,
) -> Result<OccupancyGrid, EpisodeFailure> {
    grid_for_scene(paths, scene, nav).map_err(|e| {
        EpisodeFailure::new(
            FailureKind::Scene,
            format!("navigation grid of {}: {e}", scene.display()),
        )
    })
}

impl EpisodeSet {
    /// Loads `file` (the first `limit` valid episodes), resolves the scenes, and prepares a planner and a verdict
    /// for every robot of `profiles` (and its body grids, with `bodies`).
    pub fn load(
        paths: &ProjectPaths,
        file: &Path,
        limit: Option<usize>,
        profiles: &BTreeMap<String, Arc<RobotProfile>>,
        bodies: bool,
    ) -> Result<EpisodeSet, CampaignError> {
        let mut loaded = episodes::load(file)?;
        let in_file = loaded.episodes.len() + loaded.rejected_episode_count();
        if let Some(limit) = limit {
            loaded.episodes.truncate(limit);
        }
        // VLN-CE's NDTW opens the split's ground truth at start-up; without one beside the file, nDTW is on the
        // reference paths. Only the episodes kept are read from it.
        let ground_truth = match episodes::ground_truth_path(file) {
            Some(_) => {
                let kept: HashSet<&str> = loaded.episodes.iter().map(|e| e.id()).collect();
                episodes::load_beside_for(file, |id| kept.contains(id))?
            }
            None => None,
        };
        let rejected = loaded.rejected.iter().map(ToString::to_string).collect();
        let episodes_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let entries: Vec<EpisodeEntry> = loaded
            .episodes
            .into_iter()
            .enumerate()
            .map(|(index, episode)| {
                let mut scene =
                    resolve_scene(episode.scene_id(), &paths.scenes_dir(), &episodes_dir)
                        .map_err(|e| EpisodeFailure::new(FailureKind::Scene, e.to_string()));
                let locations = ground_truth.as_ref().and_then(|gt| {
                    let path = gt.get(episode.id());
                    if path.is_none() && scene.is_ok() {
                        // Scored against the reference path instead, it would be silently unlike the others.
                        scene = Err(EpisodeFailure::new(
                            FailureKind::Refused,
                            format!(
                                "{}: episode #{index} (id {}) is not in the ground-truth file {}; regenerate that \
                                 file, or move it away to score nDTW on the reference paths",
                                file.display(),
                                episode.id(),
                                gt.path.display()
                            ),
                        ));
                    }
                    path.map(|p| p.locations.clone())
                });
                EpisodeEntry {
                    index,
                    episode,
                    scene,
                    ground_truth: locations,
                }
            })
            .collect();
        let mut set = EpisodeSet {
            file: file.to_path_buf(),
            entries,
            in_file,
            rejected,
            ndtw_reference: if ground_truth.is_some() {
                NdtwReference::GroundTruthLocations
            } else {
                NdtwReference::ReferencePath
            },
            planners: BTreeMap::new(),
            bodies: BTreeMap::new(),
            verdicts: BTreeMap::new(),
        };
        for (name, profile) in profiles {
            set.prepare_robot(paths, name, profile, bodies);
        }
        Ok(set)
    }

    /// Builds (or reads from the cache) the robot's planner (and body grid) of every scene, and judges every
    /// episode for it.
    fn prepare_robot(
        &mut self,
        paths: &ProjectPaths,
        robot: &str,
        profile: &RobotProfile,
        bodies: bool,
    ) {
        let body = NavConfig {
            margin_m: 0.0,
            ..profile.nav
        };
        for (position, entry) in self.entries.iter().enumerate() {
            let verdict = match &entry.scene {
                Err(failure) => Err(failure.clone()),
                Ok(scene) => {
                    let key = (robot.to_string(), scene.clone());
                    if bodies {
                        self.bodies
                            .entry(key.clone())
                            .or_insert_with(|| grid_of(paths, scene, &body).map(Arc::new));
                    }
                    let planner = self.planners.entry(key).or_insert_with(|| {
                        grid_of(paths, scene, &profile.nav)
                            .map(|grid| Arc::new(GridPlanner::new(grid)))
                    });
                    match planner {
                        Ok(planner) => feasibility(&self.file, entry, planner),
                        Err(failure) => Err(failure.clone()),
                    }
                }
            };
            self.verdicts.insert((robot.to_string(), position), verdict);
        }
    }

    /// The body grid of `robot` in the scene of the episode at `position` (prepared with `bodies`).
    pub fn body_grid(
        &self,
        robot: &str,
        position: usize,
    ) -> Result<&Arc<OccupancyGrid>, EpisodeFailure> {
        let scene = self.entries[position]
            .scene
            .as_ref()
            .map_err(Clone::clone)?;
        match self.bodies.get(&(robot.to_string(), scene.clone())) {
            Some(Ok(grid)) => Ok(grid),
            Some(Err(failure)) => Err(failure.clone()),
            None => Err(EpisodeFailure::new(
                FailureKind::Walker,
                format!("no body grid of robot `{robot}` was prepared for episode #{position}"),
            )),
        }
    }

    /// The planner of `robot` in the scene of the episode at `position`, or why the episode cannot run.
    pub fn planner(
        &self,
        robot: &str,
        position: usize,
    ) -> Result<&Arc<GridPlanner>, EpisodeFailure> {
        let missing = || {
            EpisodeFailure::new(
                FailureKind::Walker,
                format!("robot `{robot}` was not prepared for episode #{position}"),
            )
        };
        match self.verdicts.get(&(robot.to_string(), position)) {
            None => Err(missing()),
            Some(Err(failure)) => Err(failure.clone()),
            Some(Ok(())) => {
                let scene = self.entries[position]
                    .scene
                    .as_ref()
                    .map_err(Clone::clone)?;
                match self.planners.get(&(robot.to_string(), scene.clone())) {
                    Some(Ok(planner)) => Ok(planner),
                    Some(Err(failure)) => Err(failure.clone()),
                    None => Err(missing()),
                }
            }
        }
    }
}

/// Whether `entry` can run on `planner`'s grid: the start in free space and the goal reachable from it.
fn feasibility(
    file: &Path,
    entry: &EpisodeEntry,
    planner: &GridPlanner,
) -> Result<(), EpisodeFailure> {
    let episode = &entry.episode;
    let start = episode.start_position();
    let goal = episode.goal_position();
    let here = format!(
        "{}: episode #{} (id {})",
        file.display(),
        entry.index,
        episode.id()
    );
    let refused = |message: String| Err(EpisodeFailure::new(FailureKind::Refused, message));
    if !planner.grid().is_free(Point2::new(start.x, start.y)) {
        return refused(format!(
            "{here}: field `start_position`: ({:.2}, {:.2}) (z-up) is inside an obstacle of the scene; move the start \
             into free space",
            start.x, start.y
        ));
    }
    match planner.geodesic_distance(Point2::new(start.x, start.y), Point2::new(goal.x, goal.y)) {
        Ok(Some(_)) => Ok(()),
        Ok(None) => refused(format!(
            "{here}: field `goals[0].position`: ({:.2}, {:.2}) (z-up) is not reachable from the start",
            goal.x, goal.y
        )),
        Err(e) => refused(format!("{here}: field `goals[0].position`: {e}")),
    }
}
