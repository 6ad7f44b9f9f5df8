//! Building the Foxglove protobuf messages the log writes, from nalgebra types and sim time.
//!
//! Frames: `world` (z up), `base` (the robot's root body), `camera` (optical: x right, y down, z forward,
//! as `foxglove.CameraCalibration` and Rerun's `Pinhole` expect).

use foxglove::messages::{
    log, packed_element_field::NumericType, CameraCalibration, CompressedImage, FrameTransform,
    FrameTransforms, Log, PackedElementField, PointCloud, Pose, PoseInFrame, Quaternion, RawImage,
    Timestamp, Vector3,
};
use nalgebra::{Isometry3, Point3};

use super::EventLevel;

/// Frame id of the world.
pub const WORLD_FRAME: &str = "world";
/// Frame id of the robot base.
pub const BASE_FRAME: &str = "base";
/// Frame id of the camera (optical convention).
pub const CAMERA_FRAME: &str = "camera";

/// Foxglove timestamp of a sim time [ns from episode start] (a duration from 0, never wall-clock).
pub fn timestamp(t_ns: u64) -> Timestamp {
    let sec = u32::try_from(t_ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (t_ns % 1_000_000_000) as u32)
}

fn pose(a_from_b: &Isometry3<f64>) -> Pose {
    let t = a_from_b.translation.vector;
    let q = a_from_b.rotation.quaternion();
    Pose {
        position: Some(Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        }),
        orientation: Some(Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }),
    }
}

fn frame_transform(
    t_ns: u64,
    parent: &str,
    child: &str,
    parent_from_child: &Isometry3<f64>,
) -> FrameTransform {
    let Pose {
        position,
        orientation,
    } = pose(parent_from_child);
    FrameTransform {
        timestamp: Some(timestamp(t_ns)),
        parent_frame_id: parent.to_string(),
        child_frame_id: child.to_string(),
        translation: position,
        rotation: orientation,
    }
}

/// `/tf`: world → base and base → camera.
pub fn transforms(
    t_ns: u64,
    world_from_base: &Isometry3<f64>,
    base_from_camera: &Isometry3<f64>,
) -> FrameTransforms {
    FrameTransforms {
        transforms: vec![
            frame_transform(t_ns, WORLD_FRAME, BASE_FRAME, world_from_base),
            frame_transform(t_ns, BASE_FRAME, CAMERA_FRAME, base_from_camera),
        ],
    }
}

/// `/robot/pose`: the base pose in `world`.
pub fn base_pose(t_ns: u64, world_from_base: &Isometry3<f64>) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(timestamp(t_ns)),
        frame_id: WORLD_FRAME.to_string(),
        pose: Some(pose(world_from_base)),
    }
}

/// Encodes rows-top-first RGB8 as JPEG at `quality` (1–100).
pub fn encode_jpeg(width: u32, height: u32, rgb: &[u8], quality: u8) -> Result<Vec<u8>, String> {
    let (Ok(w), Ok(h)) = (u16::try_from(width), u16::try_from(height)) else {
        return Err(format!(
            "{width}×{height} is too large for JPEG (max 65535 per side)"
        ));
    };
    let mut jpeg = Vec::with_capacity(rgb.len() / 8);
    jpeg_encoder::Encoder::new(&mut jpeg, quality)
        .encode(rgb, w, h, jpeg_encoder::ColorType::Rgb)
        .map_err(|e| e.to_string())?;
    Ok(jpeg)
}

/// `/camera/rgb` as JPEG.
pub fn compressed_image(t_ns: u64, jpeg: Vec<u8>) -> CompressedImage {
    CompressedImage {
        timestamp: Some(timestamp(t_ns)),
        frame_id: CAMERA_FRAME.to_string(),
        data: jpeg.into(),
        format: "jpeg".to_string(),
    }
}

/// `/camera/rgb` as raw `rgb8`.
pub fn raw_image(t_ns: u64, width: u32, height: u32, rgb: Vec<u8>) -> RawImage {
    RawImage {
        timestamp: Some(timestamp(t_ns)),
        frame_id: CAMERA_FRAME.to_string(),
        width,
        height,
        encoding: "rgb8".to_string(),
        step: width.saturating_mul(3),
        data: rgb.into(),
    }
}

/// `/camera/calibration`: an undistorted pinhole with focal lengths and principal point [px].
pub fn calibration(
    t_ns: u64,
    width: u32,
    height: u32,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
) -> CameraCalibration {
    CameraCalibration {
        timestamp: Some(timestamp(t_ns)),
        frame_id: CAMERA_FRAME.to_string(),
        width,
        height,
        distortion_model: "plumb_bob".to_string(),
        d: vec![0.0; 5],
        k: vec![fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: vec![fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }
}

/// `/events`: `name` is the source ("executor", "safety"), `text` the message.
pub fn event_log(t_ns: u64, level: EventLevel, name: String, text: String) -> Log {
    let level = match level {
        EventLevel::Debug => log::Level::Debug,
        EventLevel::Info => log::Level::Info,
        EventLevel::Warning => log::Level::Warning,
        EventLevel::Error => log::Level::Error,
        EventLevel::Fatal => log::Level::Fatal,
    };
    Log {
        timestamp: Some(timestamp(t_ns)),
        level: level as i32,
        message: text,
        name,
        file: String::new(),
        line: 0,
    }
}

/// Bytes per point of [`point_cloud`]: x, y, z as `f32`.
pub const POINT_STRIDE: u32 = 12;

/// A point set in `world` (`/reference_path`, `/trajectory`, `/goal`), stored as `f32` x, y, z [m].
pub fn point_cloud(t_ns: u64, points: &[Point3<f64>]) -> PointCloud {
    let mut data = Vec::with_capacity(points.len() * POINT_STRIDE as usize);
    for p in points {
        for c in [p.x, p.y, p.z] {
            data.extend_from_slice(&(c as f32).to_le_bytes());
        }
    }
    let field = |name: &str, offset: u32| PackedElementField {
        name: name.to_string(),
        offset,
        r#type: NumericType::Float32 as i32,
    };
    PointCloud {
        timestamp: Some(timestamp(t_ns)),
        frame_id: WORLD_FRAME.to_string(),
        pose: Some(pose(&Isometry3::identity())),
        point_stride: POINT_STRIDE,
        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
        data: data.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn timestamp_splits_seconds_and_nanos() {
        let ts = timestamp(3_000_000_007);
        assert_eq!((ts.sec(), ts.nsec()), (3, 7));
    }

    #[test]
    fn transforms_name_parent_and_child_frames() {
        let world_from_base = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, 0.3),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
        );
        let tf = transforms(10, &world_from_base, &Isometry3::identity());
        assert_eq!(tf.transforms[0].parent_frame_id, "world");
        assert_eq!(tf.transforms[0].child_frame_id, "base");
        assert_eq!(tf.transforms[1].child_frame_id, "camera");
        let rotation = tf.transforms[0].rotation.unwrap();
        assert!(
            (rotation.z - 0.25f64.sin()).abs() < 1e-12
                && (rotation.w - 0.25f64.cos()).abs() < 1e-12
        );
        assert_eq!(tf.transforms[0].translation.unwrap().y, 2.0);
    }

    #[test]
    fn jpeg_starts_with_soi_and_point_cloud_packs_f32() {
        let jpeg = encode_jpeg(8, 8, &[128u8; 8 * 8 * 3], 85).unwrap();
        assert_eq!(&jpeg[..2], &[0xff, 0xd8]);
        assert!(encode_jpeg(70_000, 1, &[], 85).is_err());
        let cloud = point_cloud(0, &[Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]);
        assert_eq!(cloud.data.len(), 24);
        assert_eq!(&cloud.data[12..16], &4.0f32.to_le_bytes());
    }
}
