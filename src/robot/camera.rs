//! The egocentric camera: its configuration (resolution, field of view), pinhole intrinsics, and one rendered
//! frame (RGB + metric depth) with the camera's pose at render time.
//!
//! Frames: MuJoCo cameras look along their −z with +y up. Images and intrinsics here use the optical convention
//! of ROS, Foxglove and Rerun (x right, y down, z forward), so `world_from_camera` is the optical frame.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::error::RobotError;
use super::model_info::ModelInfo;

/// Resolution and field of view of the egocentric camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Model camera to render (default `ego`: every project robot has one, see `docs/architecture.md`).
    pub name: String,
    /// Image width [px] (default 640, as StreamVLN and LatentPilot).
    pub width: u32,
    /// Image height [px] (default 480).
    pub height: u32,
    /// Horizontal field of view [deg] (default 79).
    pub hfov_deg: f64,
    /// Shadows, reflections, skybox and multisampling off (default true: ~5 ms instead of ~35 ms a frame in
    /// software rendering).
    pub cheap: bool,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig::preset(CameraPreset::StreamVln)
    }
}

/// Named camera settings of the field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraPreset {
    /// 640×480 at 79° horizontal (StreamVLN, LatentPilot).
    StreamVln,
    /// 224×224 at 90° (R2R-CE / VLN-CE).
    R2rCe,
}

impl CameraPreset {
    /// Parses `streamvln` or `r2r-ce`.
    pub fn parse(text: &str) -> Option<CameraPreset> {
        match text {
            "streamvln" => Some(CameraPreset::StreamVln),
            "r2r-ce" | "r2r" => Some(CameraPreset::R2rCe),
            _ => None,
        }
    }
}

impl CameraConfig {
    /// The settings of `preset`.
    pub fn preset(preset: CameraPreset) -> CameraConfig {
        let (width, height, hfov_deg) = match preset {
            CameraPreset::StreamVln => (640, 480, 79.0),
            CameraPreset::R2rCe => (224, 224, 90.0),
        };
        CameraConfig {
            name: "ego".to_string(),
            width,
            height,
            hfov_deg,
            cheap: true,
        }
    }

    /// Checks ranges: 16–4096 px a side, field of view in (1°, 170°).
    pub fn validate(&self) -> Result<(), RobotError> {
        let side_ok = |v: u32| (16..=4096).contains(&v);
        if !side_ok(self.width) || !side_ok(self.height) {
            return Err(RobotError::Camera(format!(
                "camera resolution {}x{} is outside 16..4096 px a side",
                self.width, self.height
            )));
        }
        if !(self.hfov_deg > 1.0 && self.hfov_deg < 170.0) {
            return Err(RobotError::Camera(format!(
                "camera hfov_deg {} is outside (1, 170) degrees",
                self.hfov_deg
            )));
        }
        Ok(())
    }

    /// Pinhole intrinsics (square pixels, principal point at the image centre, as MuJoCo renders).
    pub fn intrinsics(&self) -> CameraIntrinsics {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let fx = (w / 2.0) / (self.hfov_deg.to_radians() / 2.0).tan();
        CameraIntrinsics {
            width: self.width,
            height: self.height,
            fx,
            fy: fx,
            cx: w / 2.0,
            cy: h / 2.0,
        }
    }
}

/// Pinhole camera intrinsics [px].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CameraIntrinsics {
    /// Image width [px].
    pub width: u32,
    /// Image height [px].
    pub height: u32,
    /// Focal length along x [px].
    pub fx: f64,
    /// Focal length along y [px].
    pub fy: f64,
    /// Principal point x [px].
    pub cx: f64,
    /// Principal point y [px].
    pub cy: f64,
}

/// Where the camera sits: the body it is fixed to and the optical frame in that body.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraMount {
    /// Body id in the compiled model.
    pub body_id: usize,
    /// Body name.
    pub body: String,
    /// Optical camera frame in the body frame.
    pub body_from_camera: Isometry3<f64>,
}

impl CameraMount {
    /// Finds camera `name` in the handshake.
    pub fn find(model: &ModelInfo, name: &str) -> Result<CameraMount, RobotError> {
        let camera = model
            .cameras
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                RobotError::Camera(format!(
                    "the model has no camera `{name}` (cameras: {:?})",
                    model.cameras.iter().map(|c| &c.name).collect::<Vec<_>>()
                ))
            })?;
        let body_id = model
            .bodies
            .iter()
            .find(|b| b.name == camera.body)
            .map(|b| b.id)
            .ok_or_else(|| {
                RobotError::Camera(format!(
                    "camera `{name}` is on body `{}`, which the handshake does not list",
                    camera.body
                ))
            })?;
        let [w, x, y, z] = camera.quat;
        let body_from_mujoco_camera = Isometry3::from_parts(
            Translation3::from(Vector3::from(camera.pos)),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
        );
        Ok(CameraMount {
            body_id,
            body: camera.body.clone(),
            body_from_camera: body_from_mujoco_camera * mujoco_camera_from_optical(),
        })
    }
}

/// MuJoCo camera frame (−z forward, +y up) from the optical frame (+z forward, +y down): a half turn about x.
pub fn mujoco_camera_from_optical() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// One rendered frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraFrame {
    /// Sim time of the rendered state [s].
    pub time: f64,
    /// Intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// RGB, row-major, top row first, 3 bytes a pixel.
    pub rgb: Vec<u8>,
    /// Metric depth along the optical axis [m], row-major, top row first.
    pub depth_m: Vec<f32>,
    /// Optical camera frame in the world at render time.
    pub world_from_camera: Isometry3<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn streamvln_intrinsics_match_the_vertical_field_mujoco_renders() {
        let k = CameraConfig::default().intrinsics();
        // A 640×480 image with a 79° horizontal field has a 63.453° vertical one (robots/h1/h1.xml rounds it to 63.4;
        // the sim sets the exact value from the request).
        let fovy = 2.0 * (k.cy / k.fy).atan();
        let expected = 2.0 * ((39.5f64).to_radians().tan() * 480.0 / 640.0).atan();
        assert_relative_eq!(fovy, expected, epsilon = 1e-12);
        assert_relative_eq!(fovy.to_degrees(), 63.453, epsilon = 1e-3);
        assert_relative_eq!(k.cx, 320.0);
    }

    #[test]
    fn r2r_preset_is_square_at_90_degrees() {
        let k = CameraConfig::preset(CameraPreset::R2rCe).intrinsics();
        assert_eq!((k.width, k.height), (224, 224));
        assert_relative_eq!(k.fx, 112.0, epsilon = 1e-9);
    }

    #[test]
    fn optical_frame_looks_along_mujoco_minus_z_with_y_down() {
        let flip = mujoco_camera_from_optical();
        let forward = flip * Vector3::z();
        let down = flip * Vector3::y();
        assert_relative_eq!(forward, -Vector3::z(), epsilon = 1e-12);
        assert_relative_eq!(down, -Vector3::y(), epsilon = 1e-12);
    }

    #[test]
    fn out_of_range_settings_are_refused_with_the_value() {
        let mut config = CameraConfig {
            width: 8,
            ..CameraConfig::default()
        };
        assert!(config.validate().unwrap_err().to_string().contains("8x480"));
        config.width = 640;
        config.hfov_deg = 180.0;
        assert!(config
            .validate()
            .unwrap_err()
            .to_string()
            .contains("hfov_deg 180"));
    }
}
