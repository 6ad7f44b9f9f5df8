//! Navigation grid of a MuJoCo world, derived from the compiled model itself, with shortest paths and geodesic
//! distances.
//!
//! Stages, one file each:
//!
//! - [`scene_geometry`]: runs `python -m gaitgap_sim.describe SCENE.xml` (the scene compiled alone, no robot) and
//!   parses its report: every geom's type, size, world pose, body, and collision flags.
//! - [`occupancy`]: rasterises the static collidable geoms that reach into the height band a walking robot cannot
//!   pass ([`NavConfig`]) into an [`OccupancyGrid`], then inflates it by the robot radius plus a margin.
//! - [`planner`]: A* on the 8-connected grid (octile costs, no corner cutting), line-of-sight string pulling,
//!   geodesic distances, and [`GridPlanner`], the grid's [`crate::metrics::GeodesicDistance`].
//! - [`cache`]: grids on disk under `<root>/.cache/gaitgap/nav/`, keyed by the sha256 of the scene file, the files it
//!   references, the describe tool and the [`NavConfig`].
//!
//! [`grid_for_scene`] ties them together. Frames: every coordinate is in the z-up world frame of the scene [m]; the
//! grid is in its x-y plane.

pub mod cache;
pub mod config;
pub mod error;
pub mod flash;
pub mod occupancy;
pub mod planner;
pub mod scene_geometry;
mod search_scratch;

use std::path::Path;

use crate::paths::ProjectPaths;

pub use cache::{CacheOutcome, NavCache};
pub use config::NavConfig;
pub use error::{NavError, PlanError};
pub use flash::FlashCollision;
pub use occupancy::{CellState, OccupancyGrid};
pub use planner::{GridPlanner, NavPath};
pub use scene_geometry::{GeomInfo, GeomType, SceneGeometry};

/// The grid of `scene` for `config`, from the project cache (`<root>/.cache/gaitgap/nav/`) or built (and stored) if
/// there is no valid entry.
pub fn grid_for_scene(
    paths: &ProjectPaths,
    scene: &Path,
    config: &NavConfig,
) -> Result<OccupancyGrid, NavError> {
    NavCache::for_project(paths)
        .load_or_build(paths, scene, config)
        .map(|(grid, _)| grid)
}
