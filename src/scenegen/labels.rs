//! The sidecar `labels.json` written next to every generated `scene.xml`, and its loader.
//!
//! All coordinates are MuJoCo world coordinates (z up), in metres; angles in radians; numbers are rounded to
//! 0.1 mm. Lists are in generation order, which is stable for a given seed and index.
//!
//! | field | meaning |
//! |---|---|
//! | `format` | `"gaitgap-scene-labels/1"` |
//! | `id`, `seed`, `index` | scene id (the folder name) and the generator inputs |
//! | `mjcf_sha256` | SHA-256 (hex) of the `scene.xml` these labels describe |
//! | `bounds` | `min_xy`, `max_xy`: the outer faces of the outer walls |
//! | `wall_height_m`, `wall_thickness_m` | 2.5 and 0.1 |
//! | `origin_room` | the room whose centre is the world origin (0, 0), a free spawn spot |
//! | `rooms[]` | `name` (unique, `<type>_<k>`), `type` (`bedroom`, `kitchen`, `living_room`, `bathroom`, `office`, `dining_room`, `hallway`), `min_xy`/`max_xy` (walkable floor, inside the wall faces), `spawn_points_xy` (suggested free spots, ≥ 0.5 m from walls and items, ≥ 1 m apart, outside doorway clear zones) |
//! | `doors[]` | `name` (the MJCF site, `door_<roomA>_<roomB>`), `rooms` (the two room names), `center_xy`, `width_m` (clear opening), `orientation` (`"along_x"` or `"along_y"`: the direction of the wall the doorway cuts; one walks through it along the other axis), `threshold` (name of the threshold geom, or `null`) |
//! | `landmarks[]` | `name` (the MJCF geom, `lm_<category>_<k>`), `category`, `room`, `shape` (`box`/`cylinder`), `center_xyz`, `half_extents_xyz` (in the landmark's own frame: width, depth, height; a cylinder has r, r, h/2), `yaw` (its front, own +y, turned about z; a multiple of π/2) |
//! | `obstacles[]` | low obstacles (only with `low_obstacles`): `name` (`obstacle_<k>`), `room`, `center_xyz`, `half_extents_xyz` |
//!
//! ```json
//! {
//!   "format": "gaitgap-scene-labels/1",
//!   "id": "house_0",
//!   "seed": 7,
//!   "index": 0,
//!   "mjcf_sha256": "5c1e…",
//!   "bounds": { "min_xy": [-3.15, -4.05], "max_xy": [9.85, 6.25] },
//!   "wall_height_m": 2.5,
//!   "wall_thickness_m": 0.1,
//!   "origin_room": "living_room_1",
//!   "rooms": [
//!     { "name": "living_room_1", "type": "living_room", "min_xy": [-3.05, -3.95], "max_xy": [3.05, 3.95],
//!       "spawn_points_xy": [[0.0, 0.0], [1.52, -2.1]] }
//!   ],
//!   "doors": [
//!     { "name": "door_living_room_1_kitchen_1", "rooms": ["living_room_1", "kitchen_1"], "center_xy": [3.1, 0.8],
//!       "width_m": 1.23, "orientation": "along_y", "threshold": "threshold_1" }
//!   ],
//!   "landmarks": [
//!     { "name": "lm_sofa_1", "category": "sofa", "room": "living_room_1", "shape": "box",
//!       "center_xyz": [-1.2, -3.48, 0.4], "half_extents_xyz": [1.0, 0.45, 0.4], "yaw": 0.0 }
//!   ],
//!   "obstacles": []
//! }
//! ```

// `!(x > 0.0)`-style checks are deliberate here: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::{SceneGenError, SceneGenResult};
use super::RoomType;

/// Value of [`SceneLabels::format`].
pub const LABELS_FORMAT: &str = "gaitgap-scene-labels/1";
/// File name of the sidecar in a scene folder.
pub const LABELS_FILE: &str = "labels.json";

/// Axis-aligned xy bounds [m].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lower corner.
    pub min_xy: [f64; 2],
    /// Upper corner.
    pub max_xy: [f64; 2],
}

/// A room.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    /// Unique name, `<type>_<k>`.
    pub name: String,
    /// Room type.
    #[serde(rename = "type")]
    pub kind: RoomType,
    /// Lower corner of the walkable floor (inside the wall faces) [m].
    pub min_xy: [f64; 2],
    /// Upper corner of the walkable floor [m].
    pub max_xy: [f64; 2],
    /// Suggested free spawn points [m].
    pub spawn_points_xy: Vec<[f64; 2]>,
}

impl Room {
    /// Whether `xy` is on this room's walkable floor (edges included).
    pub fn contains(&self, xy: [f64; 2]) -> bool {
        xy[0] >= self.min_xy[0]
            && xy[0] <= self.max_xy[0]
            && xy[1] >= self.min_xy[1]
            && xy[1] <= self.max_xy[1]
    }
}

/// Direction of the wall a doorway cuts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DoorOrientation {
    /// The wall runs along x; one passes along ±y.
    AlongX,
    /// The wall runs along y; one passes along ±x.
    AlongY,
}

/// A doorway (an opening in a wall, no door leaf).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Door {
    /// Name of the marker site in the MJCF, `door_<roomA>_<roomB>`.
    pub name: String,
    /// The two rooms it connects.
    pub rooms: [String; 2],
    /// Centre of the opening [m].
    pub center_xy: [f64; 2],
    /// Clear width [m].
    pub width_m: f64,
    /// Direction of the wall it cuts.
    pub orientation: DoorOrientation,
    /// Name of the threshold geom across it, if any.
    pub threshold: Option<String>,
}

/// A labelled piece of furniture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Landmark {
    /// Geom name, `lm_<category>_<k>`.
    pub name: String,
    /// Category (`bed`, `sofa`, …).
    pub category: String,
    /// Name of the room it stands in.
    pub room: String,
    /// `box` or `cylinder`.
    pub shape: String,
    /// Centre [m].
    pub center_xyz: [f64; 3],
    /// Half extents in its own frame: width, depth, height (cylinder: r, r, h/2) [m].
    pub half_extents_xyz: [f64; 3],
    /// Facing about z [rad].
    pub yaw: f64,
}

impl Landmark {
    /// World-frame xy footprint (min, max): `yaw` is a multiple of π/2.
    pub fn footprint_xy(&self) -> ([f64; 2], [f64; 2]) {
        let turned = (self.yaw.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-3;
        let (hx, hy) = if turned {
            (self.half_extents_xyz[1], self.half_extents_xyz[0])
        } else {
            (self.half_extents_xyz[0], self.half_extents_xyz[1])
        };
        let c = self.center_xyz;
        ([c[0] - hx, c[1] - hy], [c[0] + hx, c[1] + hy])
    }

    /// Distance in xy from `xy` to the footprint (0 inside).
    pub fn distance_xy(&self, xy: [f64; 2]) -> f64 {
        let (lo, hi) = self.footprint_xy();
        let dx = (lo[0] - xy[0]).max(0.0).max(xy[0] - hi[0]);
        let dy = (lo[1] - xy[1]).max(0.0).max(xy[1] - hi[1]);
        (dx * dx + dy * dy).sqrt()
    }
}

/// A low obstacle (a box 0.05–0.15 m high).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Geom name, `obstacle_<k>`.
    pub name: String,
    /// Name of the room it lies in.
    pub room: String,
    /// Centre [m].
    pub center_xyz: [f64; 3],
    /// Half extents (axis-aligned) [m].
    pub half_extents_xyz: [f64; 3],
}

/// Contents of `labels.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneLabels {
    /// [`LABELS_FORMAT`].
    pub format: String,
    /// Scene id (the folder name).
    pub id: String,
    /// Generator seed.
    pub seed: u64,
    /// Scene index within the seed.
    pub index: u32,
    /// SHA-256 (lower-case hex) of the scene's MJCF text.
    pub mjcf_sha256: String,
    /// Outer faces of the outer walls.
    pub bounds: Bounds,
    /// Wall height [m].
    pub wall_height_m: f64,
    /// Wall thickness [m].
    pub wall_thickness_m: f64,
    /// The room whose centre is the world origin.
    pub origin_room: String,
    /// Rooms.
    pub rooms: Vec<Room>,
    /// Doorways.
    pub doors: Vec<Door>,
    /// Landmarks.
    pub landmarks: Vec<Landmark>,
    /// Low obstacles.
    pub obstacles: Vec<Obstacle>,
}

impl SceneLabels {
    /// Loads `labels.json` from a scene folder, or from the file itself when given one. Errors name the file and,
    /// for inconsistent values, the field (`doors[2].rooms[1]`).
    pub fn load(scene_dir_or_file: impl AsRef<Path>) -> SceneGenResult<SceneLabels> {
        let given = scene_dir_or_file.as_ref();
        let path: PathBuf = if given.is_dir() {
            given.join(LABELS_FILE)
        } else {
            given.to_path_buf()
        };
        let text = std::fs::read_to_string(&path).map_err(|source| SceneGenError::Io {
            path: path.clone(),
            source,
        })?;
        Self::from_json(&text, &path)
    }

    /// Parses and validates labels text; `path` is used in error messages only.
    pub fn from_json(text: &str, path: &Path) -> SceneGenResult<SceneLabels> {
        let labels: SceneLabels =
            serde_json::from_str(text).map_err(|source| SceneGenError::LabelsParse {
                path: path.to_path_buf(),
                source,
            })?;
        labels.validate(path)?;
        Ok(labels)
    }

    /// The pretty-printed JSON text (ends with a newline).
    pub fn to_json(&self) -> SceneGenResult<String> {
        let mut s = serde_json::to_string_pretty(self).map_err(SceneGenError::Serialize)?;
        s.push('\n');
        Ok(s)
    }

    fn validate(&self, path: &Path) -> SceneGenResult<()> {
        let bad = |field: String, reason: String| SceneGenError::LabelsInvalid {
            path: path.to_path_buf(),
            field,
            reason,
        };
        if self.format != LABELS_FORMAT {
            return Err(bad(
                "format".into(),
                format!("expected \"{LABELS_FORMAT}\", found \"{}\"", self.format),
            ));
        }
        let mut names = BTreeSet::new();
        for (i, room) in self.rooms.iter().enumerate() {
            if !names.insert(room.name.as_str()) {
                return Err(bad(
                    format!("rooms[{i}].name"),
                    format!("duplicate room name \"{}\"", room.name),
                ));
            }
            if !(room.min_xy[0] < room.max_xy[0] && room.min_xy[1] < room.max_xy[1]) {
                return Err(bad(
                    format!("rooms[{i}].max_xy"),
                    "must exceed min_xy on both axes".into(),
                ));
            }
        }
        if !names.contains(self.origin_room.as_str()) {
            return Err(bad(
                "origin_room".into(),
                format!("no room named \"{}\"", self.origin_room),
            ));
        }
        for (i, door) in self.doors.iter().enumerate() {
            for (k, r) in door.rooms.iter().enumerate() {
                if !names.contains(r.as_str()) {
                    return Err(bad(
                        format!("doors[{i}].rooms[{k}]"),
                        format!("no room named \"{r}\""),
                    ));
                }
            }
            if !(door.width_m > 0.0) {
                return Err(bad(
                    format!("doors[{i}].width_m"),
                    format!("must be positive, found {}", door.width_m),
                ));
            }
        }
        let mut lm_names = BTreeSet::new();
        for (i, lm) in self.landmarks.iter().enumerate() {
            if !names.contains(lm.room.as_str()) {
                return Err(bad(
                    format!("landmarks[{i}].room"),
                    format!("no room named \"{}\"", lm.room),
                ));
            }
            if !lm_names.insert(lm.name.as_str()) {
                return Err(bad(
                    format!("landmarks[{i}].name"),
                    format!("duplicate landmark name \"{}\"", lm.name),
                ));
            }
            if lm.half_extents_xyz.iter().any(|h| !(*h > 0.0)) {
                return Err(bad(
                    format!("landmarks[{i}].half_extents_xyz"),
                    "every half extent must be positive".into(),
                ));
            }
        }
        for (i, ob) in self.obstacles.iter().enumerate() {
            if !names.contains(ob.room.as_str()) {
                return Err(bad(
                    format!("obstacles[{i}].room"),
                    format!("no room named \"{}\"", ob.room),
                ));
            }
        }
        Ok(())
    }

    /// The room whose walkable floor contains `xy` (`None` inside walls, doorways or outside).
    pub fn room_at(&self, xy: [f64; 2]) -> Option<&Room> {
        self.rooms.iter().find(|r| r.contains(xy))
    }

    /// The room named `name`.
    pub fn room(&self, name: &str) -> Option<&Room> {
        self.rooms.iter().find(|r| r.name == name)
    }

    /// Landmarks whose footprint comes within `radius` of `xy`, nearest first (ties by name).
    pub fn landmarks_near(&self, xy: [f64; 2], radius: f64) -> Vec<&Landmark> {
        let mut out: Vec<(f64, &Landmark)> = self
            .landmarks
            .iter()
            .map(|l| (l.distance_xy(xy), l))
            .filter(|(d, _)| *d <= radius)
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.name.cmp(&b.1.name)));
        out.into_iter().map(|(_, l)| l).collect()
    }

    /// Doors touching the room named `room`.
    pub fn doors_of<'a>(&'a self, room: &'a str) -> impl Iterator<Item = &'a Door> + 'a {
        self.doors
            .iter()
            .filter(move |d| d.rooms.iter().any(|r| r == room))
    }
}
