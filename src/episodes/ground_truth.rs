//! VLN-CE's ground-truth file beside an episode file: `{stem}_gt.json.gz` next to `{stem}.json.gz` (or
//! `{stem}.json`), the path of the ideal discrete follower per episode. VLN-CE's nDTW measure opens it at start-up
//! and uses its `locations` as the reference path.
//!
//! ```text
//! {"<episode_id>": {"locations": [[x, y, z], ...], "actions": [2, 1, 1, ..., 0], "forward_steps": n}, ...}
//! ```
//!
//! - Keys are episode ids as text, as VLN-CE looks them up (`str(episode.episode_id)`): integer id `17` is `"17"`.
//! - `locations` are Habitat y-up metres like the episode file; `locations[i]` is where action `i` is taken, the
//!   start first, so gaitgap's files hold one location per action and the last is where STOP is called.
//! - `actions` are VLN codes: 0 STOP, 1 FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT. `forward_steps` is the number of
//!   FORWARDs; it is optional on read, as not every published file may carry it.
//!
//! Read, `locations` become z-up exactly as the episode loader converts positions ([`super::convert`]).
//! Written, the file is always gzip, deterministic (see [`super::save`]), episodes in the order given.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};
use serde_json::Value;

use super::convert::{position_yup_from_zup, position_zup_from_yup};
use super::error::{EpisodeFileError, FieldIssue, GroundTruthError, Problem};
use super::io::{decompress, open_text, parse_json, read_text, write_json};
use super::validate::{expect_array, expect_numbers, json_type, required};

/// The largest VLN action code (TURN_RIGHT).
const MAX_ACTION_CODE: u64 = 3;
/// VLN code of FORWARD.
const FORWARD_CODE: u8 = 1;

/// One episode's ground truth, z-up.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruthPath {
    /// Where each action is taken, the start first, z-up world [m].
    pub locations: Vec<Point3<f64>>,
    /// VLN action codes: 0 STOP, 1 FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT.
    pub actions: Vec<u8>,
    /// Number of FORWARD actions, if the file says.
    pub forward_steps: Option<u64>,
}

impl GroundTruthPath {
    /// A path with `forward_steps` counted from `actions`.
    pub fn new(locations: Vec<Point3<f64>>, actions: Vec<u8>) -> GroundTruthPath {
        let forward_steps = actions.iter().filter(|&&a| a == FORWARD_CODE).count() as u64;
        GroundTruthPath {
            locations,
            actions,
            forward_steps: Some(forward_steps),
        }
    }
}

/// A ground-truth file read.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// The file read.
    pub path: PathBuf,
    /// Per episode id as text (`17`, `rxr_100`: [`super::Episode::id`]).
    pub episodes: BTreeMap<String, GroundTruthPath>,
}

impl GroundTruth {
    /// The ground truth of the episode with id `episode_id` ([`super::Episode::id`]).
    pub fn get(&self, episode_id: &str) -> Option<&GroundTruthPath> {
        self.episodes.get(episode_id)
    }
}

/// `{stem}_gt.json.gz` beside `{stem}.json.gz` or `{stem}.json`; `None` for any other name.
pub fn ground_truth_path(episode_file: &Path) -> Option<PathBuf> {
    let name = episode_file.file_name()?.to_str()?;
    let stem = name
        .strip_suffix(".json.gz")
        .or_else(|| name.strip_suffix(".json"))?;
    Some(episode_file.with_file_name(format!("{stem}_gt.json.gz")))
}

/// The ground truth beside `episode_file` ([`ground_truth_path`]); `Ok(None)` when there is none.
pub fn load_beside(
    episode_file: impl AsRef<Path>,
) -> Result<Option<GroundTruth>, GroundTruthError> {
    load_beside_for(episode_file, |_| true)
}

/// [`load_beside`], keeping only the episodes whose id `wanted` accepts (an evaluation of the first few
/// episodes of a large split parses only theirs).
pub fn load_beside_for(
    episode_file: impl AsRef<Path>,
    wanted: impl Fn(&str) -> bool,
) -> Result<Option<GroundTruth>, GroundTruthError> {
    let episode_file = episode_file.as_ref();
    let path = ground_truth_path(episode_file).ok_or_else(|| {
        GroundTruthError::UnknownEpisodeFileName {
            path: episode_file.into(),
        }
    })?;
    match path.try_exists() {
        Ok(true) => {
            let streamed = open_text(&path).and_then(|text| {
                wanted_entries(&mut serde_json::Deserializer::from_reader(text), &wanted)
            });
            match streamed {
                Some(episodes) => Ok(Some(GroundTruth {
                    path: path.clone(),
                    episodes,
                })),
                // Anything wrong: read again whole, for the message that names the problem.
                None => {
                    let mut whole = ground_truth_of_text(&path, &read_text(&path)?)?;
                    whole.episodes.retain(|id, _| wanted(id));
                    Ok(Some(whole))
                }
            }
        }
        Ok(false) => Ok(None),
        Err(source) => Err(EpisodeFileError::Io {
            path,
            action: "read",
            source,
        }
        .into()),
    }
}

/// The entries whose id `wanted` accepts of a valid ground-truth text, parsed as it is read: neither the text nor
/// the entries not wanted are held as a JSON tree (a 100,000-episode split's text alone is hundreds of megabytes).
/// `None` on any problem, which [`whole_tree`] then names.
fn wanted_entries<'de, R: serde_json::de::Read<'de>>(
    text: &mut serde_json::Deserializer<R>,
    wanted: &impl Fn(&str) -> bool,
) -> Option<BTreeMap<String, GroundTruthPath>> {
    struct Entries<'w, W> {
        wanted: &'w W,
    }
    impl<'de, W: Fn(&str) -> bool> serde::de::Visitor<'de> for Entries<'_, W> {
        type Value = BTreeMap<String, GroundTruthPath>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an object of episode ids")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut episodes = BTreeMap::new();
            while let Some(episode_id) = map.next_key::<String>()? {
                if !(self.wanted)(&episode_id) {
                    map.next_value::<serde::de::IgnoredAny>()?;
                    continue;
                }
                let value: Value = map.next_value()?;
                let parsed = parse_path(&value).map_err(|issue| {
                    serde::de::Error::custom(format!("{}: {}", issue.field, issue.problem))
                })?;
                episodes.insert(episode_id, parsed);
            }
            Ok(episodes)
        }
    }
    let episodes = serde::Deserializer::deserialize_map(&mut *text, Entries { wanted }).ok()?;
    text.end().ok()?;
    Some(episodes)
}

/// Read a ground-truth file (gzip or plain JSON, by the magic bytes).
pub fn load_ground_truth(path: impl AsRef<Path>) -> Result<GroundTruth, GroundTruthError> {
    let path = path.as_ref();
    ground_truth_of_text(path, &read_text(path)?)
}

/// [`load_ground_truth`] of a file's bytes (gzip or not); `path` names the file in messages.
pub fn load_ground_truth_bytes(
    path: &Path,
    bytes: Vec<u8>,
) -> Result<GroundTruth, GroundTruthError> {
    ground_truth_of_text(path, &decompress(path, bytes)?)
}

fn ground_truth_of_text(path: &Path, text: &[u8]) -> Result<GroundTruth, GroundTruthError> {
    match wanted_entries(
        &mut serde_json::Deserializer::from_slice(text),
        &|_: &str| true,
    ) {
        Some(episodes) => Ok(GroundTruth {
            path: path.into(),
            episodes,
        }),
        None => whole_tree(path, text),
    }
}

/// The ground truth of `text` read as one JSON tree, whose first problem names the line, or the episode and field.
/// Only a broken file pays for the tree.
fn whole_tree(path: &Path, text: &[u8]) -> Result<GroundTruth, GroundTruthError> {
    let root = parse_json(path, text)?;
    let Value::Object(root) = root else {
        return Err(GroundTruthError::NotAnObject {
            path: path.into(),
            found: json_type(&root),
        });
    };
    let mut episodes = BTreeMap::new();
    for (episode_id, value) in root {
        let parsed = parse_path(&value).map_err(|issue| GroundTruthError::BadEpisode {
            path: path.into(),
            episode_id: episode_id.clone(),
            field: issue.field,
            problem: issue.problem,
        })?;
        episodes.insert(episode_id, parsed);
    }
    Ok(GroundTruth {
        path: path.into(),
        episodes,
    })
}

/// Write `episodes` (id as text, path z-up) to `path` (a name ending in `.json.gz`), in the order given.
/// Refuses a repeated id and non-finite locations.
pub fn save_ground_truth<'a>(
    path: impl AsRef<Path>,
    episodes: impl IntoIterator<Item = (&'a str, &'a GroundTruthPath)>,
) -> Result<(), GroundTruthError> {
    let path = path.as_ref();
    if !path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.ends_with(".json.gz"))
    {
        return Err(GroundTruthError::NotJsonGz { path: path.into() });
    }
    let mut records: Vec<(&str, Record<'_>)> = Vec::new();
    let mut seen = HashSet::new();
    for (episode_id, truth) in episodes {
        if !seen.insert(episode_id) {
            return Err(GroundTruthError::DuplicateEpisode {
                path: path.into(),
                episode_id: episode_id.into(),
            });
        }
        let bad = |field: String, value: f64| GroundTruthError::BadEpisode {
            path: path.into(),
            episode_id: episode_id.into(),
            field,
            problem: Problem::NonFinite { value },
        };
        for (i, p) in truth.locations.iter().enumerate() {
            if let Some(j) = p.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!("locations[{i}][{j}]"), p[j]));
            }
        }
        records.push((
            episode_id,
            Record {
                locations: truth.locations.iter().map(position_yup_from_zup).collect(),
                actions: &truth.actions,
                forward_steps: truth.forward_steps,
            },
        ));
    }
    write_json(path, &InOrder(records), true)?;
    Ok(())
}

/// One episode as on disk.
#[derive(Serialize)]
struct Record<'a> {
    locations: Vec<[f64; 3]>,
    actions: &'a [u8],
    #[serde(skip_serializing_if = "Option::is_none")]
    forward_steps: Option<u64>,
}

/// The episodes as one JSON object, keys in the order given (a `serde_json::Map` would sort them).
struct InOrder<'a>(Vec<(&'a str, Record<'a>)>);

impl Serialize for InOrder<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (id, record) in &self.0 {
            map.serialize_entry(id, record)?;
        }
        map.end()
    }
}

/// One episode's value; the first problem found.
fn parse_path(value: &Value) -> Result<GroundTruthPath, FieldIssue> {
    let Some(object) = value.as_object() else {
        return Err(FieldIssue::new(
            "<episode>",
            Problem::WrongType {
                expected: "an object",
                found: json_type(value),
            },
        ));
    };
    let mut issues = Vec::new();
    let locations = required(object, "locations", "locations", &mut issues)
        .and_then(|v| expect_array(v, "locations", &mut issues));
    first_issue(&mut issues)?;
    let locations = locations.map(Vec::as_slice).unwrap_or_default();
    if locations.is_empty() {
        return Err(FieldIssue::new(
            "locations",
            Problem::Empty { item: "location" },
        ));
    }
    let mut points = Vec::with_capacity(locations.len());
    for (i, point) in locations.iter().enumerate() {
        let field = format!("locations[{i}]");
        expect_numbers(point, &field, 3, "numbers [x, y, z]", &mut issues);
        first_issue(&mut issues)?;
        let xyz: [f64; 3] = serde_json::from_value(point.clone())
            .map_err(|e| FieldIssue::new(field, Problem::Invalid(e.to_string())))?;
        points.push(position_zup_from_yup(xyz));
    }

    let actions = required(object, "actions", "actions", &mut issues)
        .and_then(|v| expect_array(v, "actions", &mut issues));
    first_issue(&mut issues)?;
    let mut codes = Vec::new();
    for (i, action) in actions
        .map(Vec::as_slice)
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        match action.as_u64() {
            Some(code) if code <= MAX_ACTION_CODE => codes.push(code as u8),
            _ => {
                return Err(FieldIssue::new(
                    format!("actions[{i}]"),
                    Problem::Invalid(format!(
                        "expected an action code 0-{MAX_ACTION_CODE}, got {action}"
                    )),
                ))
            }
        }
    }

    let forward_steps = match object.get("forward_steps") {
        None | Some(Value::Null) => None,
        Some(value) => Some(value.as_u64().ok_or_else(|| {
            FieldIssue::new(
                "forward_steps",
                Problem::WrongType {
                    expected: "an integer >= 0",
                    found: json_type(value),
                },
            )
        })?),
    };
    Ok(GroundTruthPath {
        locations: points,
        actions: codes,
        forward_steps,
    })
}

/// The first of `issues`, as an error.
fn first_issue(issues: &mut Vec<FieldIssue>) -> Result<(), FieldIssue> {
    if issues.is_empty() {
        Ok(())
    } else {
        Err(issues.swap_remove(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_streamed_read_is_the_whole_tree_read_and_keeps_only_what_is_wanted() {
        let demo = crate::paths::ProjectPaths::discover()
            .scenes_dir()
            .join("episodes")
            .join("demo.json.gz");
        let whole = load_ground_truth(ground_truth_path(&demo).expect("a gt name")).expect("loads");
        let tree =
            whole_tree(&whole.path, &read_text(&whole.path).expect("reads")).expect("parses");
        assert_eq!(tree.episodes, whole.episodes);
        assert!(whole.episodes.len() > 2);
        let first = whole.episodes.keys().next().expect("one").clone();
        let some = load_beside_for(&demo, |id| id == first)
            .expect("loads")
            .expect("exists");
        assert_eq!(some.episodes.keys().collect::<Vec<_>>(), [&first]);
        assert_eq!(some.episodes[&first], whole.episodes[&first]);
    }

    #[test]
    fn the_file_name_is_the_stem_with_gt() {
        for (episodes, truth) in [
            ("data/val_unseen.json.gz", "data/val_unseen_gt.json.gz"),
            ("demo.json", "demo_gt.json.gz"),
        ] {
            assert_eq!(
                ground_truth_path(Path::new(episodes)),
                Some(PathBuf::from(truth))
            );
        }
        assert_eq!(ground_truth_path(Path::new("demo.txt")), None);
    }

    #[test]
    fn forward_steps_counts_the_forwards() {
        let path = GroundTruthPath::new(vec![Point3::origin(); 4], vec![1, 2, 1, 0]);
        assert_eq!(path.forward_steps, Some(2));
    }
}
