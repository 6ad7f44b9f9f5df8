//! The compiled geometry of a scene, as reported by `python -m gaitgap_sim.describe` (see that module's docs).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use nalgebra::{Matrix3, Point3, Vector3};
use serde::Deserialize;

use super::error::NavError;
use crate::paths::ProjectPaths;

/// MuJoCo geom types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeomType {
    /// Infinite plane (`size` is for rendering only); solid below its local z = 0.
    Plane,
    /// Height field.
    Hfield,
    /// Sphere, `size[0]` = radius.
    Sphere,
    /// Capsule along local z, `size` = (radius, half-length of the cylinder part).
    Capsule,
    /// Ellipsoid, `size` = semi-axes.
    Ellipsoid,
    /// Cylinder along local z, `size` = (radius, half-height).
    Cylinder,
    /// Box, `size` = half-sizes.
    Box,
    /// Mesh (bounded by its world-space `aabb`).
    Mesh,
    /// Signed distance field (bounded by its world-space `aabb`).
    Sdf,
    /// A type this version does not know.
    #[serde(other)]
    Unknown,
}

/// Axis-aligned world box [m].
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
pub struct Aabb3 {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

/// One compiled geom.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct GeomInfo {
    /// Name (empty when unnamed).
    pub name: String,
    /// Type.
    #[serde(rename = "type")]
    pub geom_type: GeomType,
    /// MuJoCo `geom_size` [m].
    pub size: [f64; 3],
    /// World position [m].
    pub pos: [f64; 3],
    /// World-from-geom rotation, row-major.
    pub mat: [f64; 9],
    /// Name of the body.
    pub body: String,
    /// The body is welded to the world (no joint up to the world).
    pub body_static: bool,
    /// The body is a mocap body (welded, but moved by the user).
    #[serde(default)]
    pub body_mocap: bool,
    /// Contact type bits.
    pub contype: i32,
    /// Contact affinity bits.
    pub conaffinity: i32,
    /// Visualisation group.
    pub group: i32,
    /// World-space bounding box (mesh, hfield, sdf geoms).
    #[serde(default)]
    pub aabb: Option<Aabb3>,
}

impl GeomInfo {
    /// World position.
    pub fn world_pos(&self) -> Point3<f64> {
        Point3::new(self.pos[0], self.pos[1], self.pos[2])
    }

    /// World-from-geom rotation.
    pub fn world_from_geom(&self) -> Matrix3<f64> {
        Matrix3::from_row_slice(&self.mat)
    }

    /// The geom's local z axis in the world (a plane's normal, a capsule's or cylinder's axis).
    pub fn axis_z_in_world(&self) -> Vector3<f64> {
        self.world_from_geom().column(2).into_owned()
    }

    /// Takes part in collisions (`contype | conaffinity ≠ 0`).
    pub fn is_collidable(&self) -> bool {
        (self.contype | self.conaffinity) != 0
    }

    /// Never moves: static body that is not a mocap body.
    pub fn is_fixed(&self) -> bool {
        self.body_static && !self.body_mocap
    }
}

/// The model's `<statistic>`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
pub struct Statistic {
    /// `stat.extent` [m].
    pub extent: f64,
    /// `stat.center` [m].
    pub center: [f64; 3],
}

/// Everything the describe tool reports about a scene.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct SceneGeometry {
    /// The scene path, as passed to the tool.
    pub scene: PathBuf,
    /// MuJoCo version that compiled it.
    pub mujoco_version: String,
    /// `stat.extent`, `stat.center`.
    pub stat: Statistic,
    /// Every geom, in model order.
    pub geoms: Vec<GeomInfo>,
}

impl SceneGeometry {
    /// Runs `paths.python -m gaitgap_sim.describe scene` with `PYTHONPATH` = `paths.sim_package_dir()` (prepended
    /// to any existing `PYTHONPATH`) and parses its report.
    pub fn describe(paths: &ProjectPaths, scene: &Path) -> Result<SceneGeometry, NavError> {
        if !paths.python.exists() {
            return Err(NavError::PythonNotFound {
                path: paths.python.clone(),
            });
        }
        let mut python_path = paths.sim_package_dir().into_os_string();
        if let Some(existing) = std::env::var_os("PYTHONPATH") {
            python_path.push(":");
            python_path.push(existing);
        }
        let output = Command::new(&paths.python)
            .args(["-m", "gaitgap_sim.describe"])
            .arg(scene)
            .env("PYTHONPATH", python_path)
            .stdin(Stdio::null())
            .output()
            .map_err(|source| NavError::Spawn {
                program: paths.python.clone(),
                source,
            })?;
        if !output.status.success() {
            return Err(NavError::DescribeFailed {
                scene: scene.to_path_buf(),
                status: output.status.to_string(),
                stderr: String::from_utf8_lossy(&output.stderr).trim().to_string(),
            });
        }
        SceneGeometry::from_json(scene, &output.stdout)
    }

    /// Parses a report (the tool's stdout).
    pub fn from_json(scene: &Path, json: &[u8]) -> Result<SceneGeometry, NavError> {
        serde_json::from_slice(json).map_err(|source| NavError::ParseReport {
            scene: scene.to_path_buf(),
            source,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_report_with_unknown_types_and_defaults() {
        let json = br#"{"scene":"s.xml","mujoco_version":"4.0.1","stat":{"extent":2.0,"center":[0,0,0.5]},
          "geoms":[{"name":"floor","type":"plane","size":[0,0,0.05],"pos":[0,0,0],"mat":[1,0,0,0,1,0,0,0,1],
          "body":"world","body_static":true,"contype":1,"conaffinity":1,"group":0},
          {"name":"","type":"unknown(9)","size":[1,1,1],"pos":[0,0,0],"mat":[1,0,0,0,1,0,0,0,1],
          "body":"b","body_static":false,"body_mocap":true,"contype":0,"conaffinity":0,"group":3}]}"#;
        let g = SceneGeometry::from_json(Path::new("s.xml"), json).unwrap();
        assert_eq!(g.geoms[0].geom_type, GeomType::Plane);
        assert!(g.geoms[0].is_collidable() && g.geoms[0].is_fixed());
        assert_eq!(g.geoms[1].geom_type, GeomType::Unknown);
        assert!(!g.geoms[1].is_collidable() && !g.geoms[1].is_fixed());
        let err = SceneGeometry::from_json(Path::new("s.xml"), b"{").unwrap_err();
        assert!(err.to_string().contains("s.xml"));
    }
}
