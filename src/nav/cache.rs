//! Grids on disk, keyed by content.
//!
//! The key is the sha256 of: a format tag, the scene file's bytes, the bytes of every file its `file="…"`
//! attributes name (recursively through `<include>`s; each looked up under the scene's folder joined with the
//! compiler's `meshdir`, `texturedir`, `assetdir`, then the folder itself; a missing one hashes as its name and
//! "missing"), the describe tool's source, and the [`NavConfig`] (JSON). Entries live in
//! `<root>/.cache/gaitgap/nav/<key>.grid` as gzip of `GGNAVGRID1\n`, one line of JSON header, then one byte per cell.
//! They are written to a temporary file and renamed into place; an entry that does not decode (truncated, wrong
//! key, bad cell byte) is ignored and rebuilt.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use flate2::read::GzDecoder;
use flate2::write::GzEncoder;
use flate2::Compression;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::config::NavConfig;
use super::error::NavError;
use super::occupancy::{CellState, OccupancyGrid};
use super::scene_geometry::SceneGeometry;
use crate::paths::ProjectPaths;

const MAGIC: &[u8] = b"GGNAVGRID1\n";
/// Bump when the rasterisation rules change, so old entries miss.
const FORMAT_TAG: &str = "gaitgap-nav-grid-v1";
const MAX_INCLUDE_DEPTH: usize = 16;

/// Where a grid came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CacheOutcome {
    /// A valid entry was read.
    Hit,
    /// No entry: built and stored.
    Built,
    /// An entry existed but did not decode: rebuilt and stored.
    Rebuilt,
}

/// A folder of cached grids.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NavCache {
    /// The folder.
    pub dir: PathBuf,
}

#[derive(Serialize, Deserialize)]
struct Header {
    key: String,
    origin_xy: [f64; 2],
    resolution_m: f64,
    width: usize,
    height: usize,
}

impl NavCache {
    /// `<root>/.cache/gaitgap/nav/`.
    pub fn for_project(paths: &ProjectPaths) -> NavCache {
        NavCache::at(paths.root.join(".cache/gaitgap/nav"))
    }

    /// A cache in `dir`.
    pub fn at(dir: impl Into<PathBuf>) -> NavCache {
        NavCache { dir: dir.into() }
    }

    /// Content key of `scene` for `config` (hex sha256; see the module docs).
    pub fn key(paths: &ProjectPaths, scene: &Path, config: &NavConfig) -> Result<String, NavError> {
        let bytes = std::fs::read(scene).map_err(|source| NavError::SceneUnreadable {
            scene: scene.to_path_buf(),
            source,
        })?;
        let mut hasher = Sha256::new();
        hasher.update(FORMAT_TAG.as_bytes());
        hash_chunk(&mut hasher, &bytes);
        let base = scene.parent().unwrap_or(Path::new("."));
        let mut visited = vec![scene.to_path_buf()];
        hash_references(&mut hasher, &bytes, base, &mut visited, 0);
        let tool = paths.sim_package_dir().join("gaitgap_sim/describe.py");
        hash_chunk(&mut hasher, &std::fs::read(tool).unwrap_or_default());
        hash_chunk(&mut hasher, &serde_json::to_vec(config).unwrap_or_default());
        Ok(hex(&hasher.finalize()))
    }

    /// Path of the entry for `key`.
    pub fn entry_path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{key}.grid"))
    }

    /// The grid stored under `key`; `None` if absent or undecodable.
    pub fn load(&self, key: &str) -> Option<OccupancyGrid> {
        let compressed = std::fs::read(self.entry_path(key)).ok()?;
        decode(&compressed, key)
    }

    /// Stores `grid` under `key` (temporary file in the same folder, then rename).
    pub fn store(&self, key: &str, grid: &OccupancyGrid) -> Result<PathBuf, NavError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| NavError::CacheIo { path, source }
        };
        std::fs::create_dir_all(&self.dir).map_err(io(&self.dir))?;
        let header = Header {
            key: key.to_string(),
            origin_xy: [grid.origin_xy.x, grid.origin_xy.y],
            resolution_m: grid.resolution_m,
            width: grid.width,
            height: grid.height,
        };
        let mut encoder = GzEncoder::new(Vec::new(), Compression::fast());
        let mut raw = MAGIC.to_vec();
        raw.extend(serde_json::to_vec(&header).unwrap_or_default());
        raw.push(b'\n');
        raw.extend(grid.cells.iter().map(|c| c.as_byte()));
        let path = self.entry_path(key);
        encoder.write_all(&raw).map_err(io(&path))?;
        let compressed = encoder.finish().map_err(io(&path))?;
        let tmp = self.dir.join(format!(".{key}.{}.tmp", std::process::id()));
        std::fs::write(&tmp, compressed).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(|source| {
            let _ = std::fs::remove_file(&tmp);
            NavError::CacheIo {
                path: path.clone(),
                source,
            }
        })?;
        Ok(path)
    }

    /// The grid of `scene` for `config`: from the cache, else described, built and stored.
    pub fn load_or_build(
        &self,
        paths: &ProjectPaths,
        scene: &Path,
        config: &NavConfig,
    ) -> Result<(OccupancyGrid, CacheOutcome), NavError> {
        config.validate()?;
        let key = NavCache::key(paths, scene, config)?;
        let existed = self.entry_path(&key).exists();
        if let Some(grid) = self.load(&key) {
            return Ok((grid, CacheOutcome::Hit));
        }
        let geometry = SceneGeometry::describe(paths, scene)?;
        let grid = OccupancyGrid::build(&geometry, config)?;
        self.store(&key, &grid)?;
        let outcome = if existed {
            CacheOutcome::Rebuilt
        } else {
            CacheOutcome::Built
        };
        Ok((grid, outcome))
    }
}

fn hash_chunk(hasher: &mut Sha256, bytes: &[u8]) {
    hasher.update((bytes.len() as u64).to_le_bytes());
    hasher.update(bytes);
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Values of attribute `name` (exactly, preceded by whitespace) in an XML text.
fn attribute_values<'t>(text: &'t str, name: &str) -> Vec<&'t str> {
    let mut values = vec![];
    let pattern = format!("{name}=");
    let mut from = 0;
    while let Some(found) = text[from..].find(&pattern) {
        let at = from + found;
        from = at + pattern.len();
        let preceded_by_space = text[..at]
            .chars()
            .next_back()
            .is_some_and(char::is_whitespace);
        let rest = &text[from..];
        let Some(quote) = rest.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            continue;
        };
        if let Some(end) = rest[1..].find(quote) {
            if preceded_by_space {
                values.push(&rest[1..1 + end]);
            }
        }
    }
    values
}

fn hash_references(
    hasher: &mut Sha256,
    xml: &[u8],
    base: &Path,
    visited: &mut Vec<PathBuf>,
    depth: usize,
) {
    let text = String::from_utf8_lossy(xml);
    let mut dirs: Vec<PathBuf> = ["meshdir", "texturedir", "assetdir"]
        .iter()
        .flat_map(|attr| attribute_values(&text, attr))
        .map(|dir| base.join(dir))
        .collect();
    dirs.push(base.to_path_buf());
    for file in attribute_values(&text, "file") {
        hasher.update(file.as_bytes());
        let found = dirs.iter().map(|d| d.join(file)).find(|p| p.is_file());
        match found.and_then(|p| std::fs::read(&p).ok().map(|b| (p, b))) {
            Some((path, bytes)) => {
                hash_chunk(hasher, &bytes);
                let is_xml = path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
                if is_xml && depth < MAX_INCLUDE_DEPTH && !visited.contains(&path) {
                    visited.push(path);
                    hash_references(hasher, &bytes, base, visited, depth + 1);
                }
            }
            None => hasher.update(b"missing"),
        }
    }
}

fn decode(compressed: &[u8], key: &str) -> Option<OccupancyGrid> {
    let mut raw = Vec::new();
    GzDecoder::new(compressed).read_to_end(&mut raw).ok()?;
    let rest = raw.strip_prefix(MAGIC)?;
    let newline = rest.iter().position(|b| *b == b'\n')?;
    let header: Header = serde_json::from_slice(&rest[..newline]).ok()?;
    let body = &rest[newline + 1..];
    let ok = header.key == key
        && header.width.checked_mul(header.height) == Some(body.len())
        && header.resolution_m.is_finite()
        && header.resolution_m > 0.0;
    if !ok {
        return None;
    }
    let cells = body
        .iter()
        .map(|b| CellState::from_byte(*b))
        .collect::<Option<Vec<_>>>()?;
    Some(OccupancyGrid {
        origin_xy: Point2::new(header.origin_xy[0], header.origin_xy[1]),
        resolution_m: header.resolution_m,
        width: header.width,
        height: header.height,
        cells,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn attribute_scan_finds_exact_names_only() {
        let xml =
            r#"<mesh file="a.stl"/><texture fileright='r.png' file='t.png'/><x profile="no"/>"#;
        assert_eq!(attribute_values(xml, "file"), vec!["a.stl", "t.png"]);
    }

    #[test]
    fn round_trip_and_corruption() {
        let dir =
            std::env::temp_dir().join(format!("gaitgap-nav-cache-unit-{}", std::process::id()));
        let cache = NavCache::at(&dir);
        let grid = OccupancyGrid {
            origin_xy: Point2::new(-1.0, -2.0),
            resolution_m: 0.5,
            width: 3,
            height: 2,
            cells: vec![
                CellState::Free,
                CellState::Inflated,
                CellState::Occupied,
                CellState::Free,
                CellState::Free,
                CellState::Occupied,
            ],
        };
        let path = cache.store("k", &grid).unwrap();
        assert_eq!(cache.load("k"), Some(grid));
        assert_eq!(cache.load("other"), None);
        std::fs::write(&path, b"garbage").unwrap();
        assert_eq!(cache.load("k"), None);
        let _ = std::fs::remove_dir_all(dir);
    }
}
