//! The ROS 2 messages the log writes (`sensor_msgs/msg/Image`, `sensor_msgs/msg/JointState`): their `.msg`
//! definitions as MCAP `ros2msg` schemas, and CDR encoders and decoders.

use super::cdr::{CdrError, CdrReader, CdrWriter};

/// MCAP schema encoding of ROS 2 message definitions.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// MCAP message encoding of ROS 2 messages.
pub const MESSAGE_ENCODING: &str = "cdr";

/// Separator between a definition and each dependency in a `ros2msg` schema (80 `=`).
const DEPENDENCY_SEPARATOR: &str =
    "================================================================================\n";

const HEADER_MSG: &str = "\
# Standard metadata for higher-level stamped data types.
builtin_interfaces/Time stamp
string frame_id
";

const TIME_MSG: &str = "\
# Time indicates a specific point in time, relative to a clock's 0 point.
int32 sec
uint32 nanosec
";

const IMAGE_MSG: &str = "\
# This message contains an uncompressed image
std_msgs/Header header
uint32 height
uint32 width
string encoding
uint8 is_bigendian
uint32 step
uint8[] data
";

const JOINT_STATE_MSG: &str = "\
# This is a message that holds data to describe the state of a set of torque controlled joints.
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
";

/// Schema name of images.
pub const IMAGE_SCHEMA_NAME: &str = "sensor_msgs/msg/Image";
/// Schema name of joint states.
pub const JOINT_STATE_SCHEMA_NAME: &str = "sensor_msgs/msg/JointState";

/// `definition` followed by `std_msgs/Header` and `builtin_interfaces/Time`, as rosbag2 writes it.
fn with_header_dependencies(definition: &str) -> String {
    format!(
        "{definition}{DEPENDENCY_SEPARATOR}MSG: std_msgs/Header\n{HEADER_MSG}\
         {DEPENDENCY_SEPARATOR}MSG: builtin_interfaces/Time\n{TIME_MSG}"
    )
}

/// `ros2msg` schema data of `sensor_msgs/msg/Image`.
pub fn image_schema() -> String {
    with_header_dependencies(IMAGE_MSG)
}

/// `ros2msg` schema data of `sensor_msgs/msg/JointState`.
pub fn joint_state_schema() -> String {
    with_header_dependencies(JOINT_STATE_MSG)
}

/// `builtin_interfaces/Time` of a sim time [ns from episode start] (saturates past 2³¹ s).
fn stamp(t_ns: u64) -> (i32, u32) {
    let sec = i32::try_from(t_ns / 1_000_000_000).unwrap_or(i32::MAX);
    (sec, (t_ns % 1_000_000_000) as u32)
}

fn write_header(w: &mut CdrWriter, t_ns: u64, frame_id: &str) {
    let (sec, nanosec) = stamp(t_ns);
    w.i32(sec);
    w.u32(nanosec);
    w.string(frame_id);
}

/// A `std_msgs/Header`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Header {
    /// `stamp.sec`.
    pub sec: i32,
    /// `stamp.nanosec`.
    pub nanosec: u32,
    /// `frame_id`.
    pub frame_id: String,
}

fn read_header(r: &mut CdrReader<'_>) -> Result<Header, CdrError> {
    Ok(Header {
        sec: r.i32()?,
        nanosec: r.u32()?,
        frame_id: r.string()?,
    })
}

/// CDR payload of a `32FC1` depth `sensor_msgs/msg/Image` [m], rows top first.
pub fn encode_depth_image(
    t_ns: u64,
    frame_id: &str,
    width: u32,
    height: u32,
    depth_m: &[f32],
) -> Vec<u8> {
    let mut w = CdrWriter::with_capacity(64 + frame_id.len() + depth_m.len() * 4);
    write_header(&mut w, t_ns, frame_id);
    w.u32(height);
    w.u32(width);
    w.string("32FC1");
    w.u8(0); // is_bigendian
    w.u32(width.saturating_mul(4)); // step [bytes per row]
    w.f32_as_u8_seq(depth_m);
    w.into_bytes()
}

/// A decoded `sensor_msgs/msg/Image`.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// `header`.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Pixel encoding, e.g. `32FC1`.
    pub encoding: String,
    /// 1 when the data is big-endian.
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    /// Pixel bytes.
    pub data: Vec<u8>,
}

/// Decodes a `sensor_msgs/msg/Image` CDR payload.
pub fn decode_image(payload: &[u8]) -> Result<Image, CdrError> {
    let mut r = CdrReader::new(payload)?;
    Ok(Image {
        header: read_header(&mut r)?,
        height: r.u32()?,
        width: r.u32()?,
        encoding: r.string()?,
        is_bigendian: r.u8()?,
        step: r.u32()?,
        data: r.u8_seq()?.to_vec(),
    })
}

/// CDR payload of a `sensor_msgs/msg/JointState` (positions [rad], velocities [rad/s], efforts [N·m]).
pub fn encode_joint_state(
    t_ns: u64,
    names: &[String],
    position: &[f64],
    velocity: &[f64],
    effort: &[f64],
) -> Vec<u8> {
    let name_bytes: usize = names.iter().map(|n| n.len() + 8).sum();
    let mut w = CdrWriter::with_capacity(
        48 + name_bytes + 8 * (position.len() + velocity.len() + effort.len()),
    );
    write_header(&mut w, t_ns, "");
    w.string_seq(names);
    w.f64_seq(position);
    w.f64_seq(velocity);
    w.f64_seq(effort);
    w.into_bytes()
}

/// A decoded `sensor_msgs/msg/JointState`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointState {
    /// `header`.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions [rad].
    pub position: Vec<f64>,
    /// Velocities [rad/s].
    pub velocity: Vec<f64>,
    /// Efforts [N·m].
    pub effort: Vec<f64>,
}

/// Decodes a `sensor_msgs/msg/JointState` CDR payload.
pub fn decode_joint_state(payload: &[u8]) -> Result<JointState, CdrError> {
    let mut r = CdrReader::new(payload)?;
    Ok(JointState {
        header: read_header(&mut r)?,
        name: r.string_seq()?,
        position: r.f64_seq()?,
        velocity: r.f64_seq()?,
        effort: r.f64_seq()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_append_header_and_time_after_separators() {
        let schema = image_schema();
        assert!(schema.starts_with(
            "# This message contains an uncompressed image\nstd_msgs/Header header\n"
        ));
        let parts: Vec<&str> = schema.split(DEPENDENCY_SEPARATOR).collect();
        assert_eq!(parts.len(), 3);
        assert!(parts[1].starts_with("MSG: std_msgs/Header\n"));
        assert!(parts[1].contains("builtin_interfaces/Time stamp\nstring frame_id\n"));
        assert!(parts[2].starts_with("MSG: builtin_interfaces/Time\n"));
        assert!(parts[2].ends_with("int32 sec\nuint32 nanosec\n"));
        assert!(joint_state_schema().contains("string[] name\nfloat64[] position\n"));
    }

    /// 2×1 depth image at t = 1.5 s, frame "c": every byte by hand.
    #[test]
    fn tiny_depth_image_matches_hand_computed_bytes() {
        let bytes = encode_depth_image(1_500_000_000, "c", 2, 1, &[1.0, 2.0]);
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0, 1, 0, 0,                                  // CDR_LE
            1, 0, 0, 0,                                  // 0: sec = 1
            0x00, 0x65, 0xcd, 0x1d,                      // 4: nanosec = 500 000 000
            2, 0, 0, 0, b'c', 0,                         // 8: frame_id "c"
            0, 0,                                        // 14: pad to 16
            1, 0, 0, 0,                                  // 16: height
            2, 0, 0, 0,                                  // 20: width
            6, 0, 0, 0, b'3', b'2', b'F', b'C', b'1', 0, // 24: encoding
            0,                                           // 34: is_bigendian
            0,                                           // 35: pad to 36
            8, 0, 0, 0,                                  // 36: step
            8, 0, 0, 0,                                  // 40: data length
            0, 0, 0x80, 0x3f, 0, 0, 0, 0x40,             // 44: 1.0f32, 2.0f32
        ];
        assert_eq!(bytes, expected);
        let image = decode_image(&bytes).unwrap();
        assert_eq!(
            image.header,
            Header {
                sec: 1,
                nanosec: 500_000_000,
                frame_id: "c".into()
            }
        );
        assert_eq!((image.width, image.height, image.step), (2, 1, 8));
        assert_eq!(image.encoding, "32FC1");
    }

    #[test]
    fn joint_state_round_trips() {
        let names = vec!["a".to_string(), "knee".to_string()];
        let bytes = encode_joint_state(20_000_000, &names, &[0.1, 0.2], &[1.0, 2.0], &[-3.0, 4.0]);
        let js = decode_joint_state(&bytes).unwrap();
        assert_eq!(js.header.nanosec, 20_000_000);
        assert_eq!(js.name, names);
        assert_eq!(js.position, vec![0.1, 0.2]);
        assert_eq!(js.velocity, vec![1.0, 2.0]);
        assert_eq!(js.effort, vec![-3.0, 4.0]);
    }
}
