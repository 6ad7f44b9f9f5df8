//! The shared-memory wire layout between the policy process (Rust) and the sim process (Python).
//!
//! This file is the single definition of the protocol: the `gaitgap_bridge` pyo3 extension compiles this
//! very file (`#[path]`), so both sides compute offsets with the same code. It depends on `core` only.
//!
//! A segment is: [`Header`] (magic, version, capacities, the offset and size of every region), then the
//! [`Control`] block (sequence counters and lifecycle words), then 64-byte aligned data regions whose
//! sizes follow from the [`Capacity`]. All numbers are little-endian native `u32`/`u64`/`f64`; quaternions
//! are MuJoCo's `(w, x, y, z)`.

use core::mem::size_of;
use core::sync::atomic::AtomicU32;

/// First eight bytes of every segment.
pub const MAGIC: [u8; 8] = *b"GAITGAP1";
/// Bumped whenever any struct or region in this file changes.
pub const PROTOCOL_VERSION: u32 = 1;
/// Alignment of every region (one cache line).
pub const ALIGN: u64 = 64;

/// Command flags (bit set in [`CommandHeader::flags`]).
pub mod command_flags {
    /// Sim exits cleanly after reading this command; no step is taken.
    pub const QUIT: u32 = 1 << 0;
    /// Reset to the `home` keyframe before anything else in this command.
    pub const RESET_HOME: u32 = 1 << 1;
    /// Set the free-joint pose to `base_pose` and zero all velocities before stepping.
    pub const SET_BASE_POSE: u32 = 1 << 2;
    /// Add `base_velocity_delta` to the free-joint velocity (a push) before stepping.
    pub const ADD_BASE_VELOCITY: u32 = 1 << 3;
    /// Render the egocentric camera into the image regions after stepping.
    pub const RENDER: u32 = 1 << 4;
    /// Set the friction of every geom (first coefficient) to `friction` before stepping.
    pub const SET_FRICTION: u32 = 1 << 5;
}

/// Lifecycle of the sim process, stored in [`Control::sim_status`].
pub mod sim_status {
    /// Segment created; no sim attached yet.
    pub const CREATED: u32 = 0;
    /// The sim mapped the segment and validated the header.
    pub const ATTACHED: u32 = 1;
    /// The model is compiled and the handshake is written.
    pub const READY: u32 = 2;
    /// The sim ended after a QUIT command.
    pub const EXITED: u32 = 3;
    /// The sim hit a fatal error; its text is in the error region.
    pub const FAILED: u32 = 4;
}

/// Maximum model sizes a segment can carry. Written in the header; the sim refuses a model that does not fit.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    /// Maximum `nq` (generalised positions).
    pub max_nq: u32,
    /// Maximum `nv` (degrees of freedom).
    pub max_nv: u32,
    /// Maximum `nu` (actuators).
    pub max_nu: u32,
    /// Maximum `nbody` (including the world body).
    pub max_nbody: u32,
    /// Maximum `nsensordata` (sensor output scalars).
    pub max_nsensordata: u32,
    /// Maximum number of bodies whose translational Jacobian is published every tick.
    pub max_jacobian_bodies: u32,
    /// Bytes reserved for the launch request (JSON).
    pub launch_bytes: u32,
    /// Bytes reserved for the handshake (JSON).
    pub handshake_bytes: u32,
    /// Bytes reserved for the sim's fatal error text.
    pub error_bytes: u32,
    /// Camera image width [px] (0: no image regions).
    pub image_width: u32,
    /// Camera image height [px] (0: no image regions).
    pub image_height: u32,
    /// Padding; always zero.
    pub reserved: u32,
}

impl Default for Capacity {
    /// Room for both project robots with margin, and no camera.
    fn default() -> Self {
        Self {
            max_nq: 128,
            max_nv: 128,
            max_nu: 64,
            max_nbody: 256,
            max_nsensordata: 512,
            max_jacobian_bodies: 8,
            launch_bytes: 64 * 1024,
            handshake_bytes: 1024 * 1024,
            error_bytes: 64 * 1024,
            image_width: 0,
            image_height: 0,
            reserved: 0,
        }
    }
}

/// Where a region lies, in bytes from the start of the segment.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Region {
    /// Byte offset from the start of the segment (a multiple of [`ALIGN`]).
    pub offset: u64,
    /// Size in bytes.
    pub size: u64,
}

/// Offsets and sizes of every region. Computed by [`Layout::compute`] and stored in the header, so the
/// attaching side can check that it computes the same thing.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Layout {
    /// [`Control`] block.
    pub control: Region,
    /// Launch request, JSON, written by the policy process before it spawns the sim.
    pub launch: Region,
    /// Handshake, JSON, written once by the sim after the model is compiled.
    pub handshake: Region,
    /// Fatal error text, UTF-8, written by the sim.
    pub error: Region,
    /// [`StateHeader`].
    pub state_header: Region,
    /// `qpos` [f64; max_nq].
    pub qpos: Region,
    /// `qvel` [f64; max_nv].
    pub qvel: Region,
    /// `qfrc_bias` [f64; max_nv]: gravity, Coriolis and centrifugal forces.
    pub qfrc_bias: Region,
    /// `actuator_force` [f64; max_nu]: torque applied by each actuator on the last physics step.
    pub actuator_force: Region,
    /// `sensordata` [f64; max_nsensordata].
    pub sensordata: Region,
    /// `xpos` [f64; 3 · max_nbody]: body frame origins in the world.
    pub xpos: Region,
    /// `xquat` [f64; 4 · max_nbody]: body orientations in the world (w, x, y, z).
    pub xquat: Region,
    /// Translational Jacobians [f64; max_jacobian_bodies · 3 · max_nv], row-major 3 × nv each.
    pub body_jacobian: Region,
    /// [`CommandHeader`].
    pub command_header: Region,
    /// Target joint position per actuator [f64; max_nu] (rad).
    pub q_target: Region,
    /// Target joint velocity per actuator [f64; max_nu] (rad/s).
    pub dq_target: Region,
    /// Position gain per actuator [f64; max_nu] (N·m/rad).
    pub kp: Region,
    /// Velocity gain per actuator [f64; max_nu] (N·m·s/rad).
    pub kd: Region,
    /// Feed-forward torque per actuator [f64; max_nu] (N·m).
    pub tau_ff: Region,
    /// RGB image [u8; 3 · w · h], row-major, top row first.
    pub rgb: Region,
    /// Metric depth image [f32; w · h] (m).
    pub depth: Region,
}

/// The segment's first bytes.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// [`MAGIC`].
    pub magic: [u8; 8],
    /// [`PROTOCOL_VERSION`] of the creator.
    pub protocol_version: u32,
    /// `size_of::<Header>()` of the creator.
    pub header_size: u32,
    /// Size of the whole segment in bytes.
    pub total_size: u64,
    /// Capacities the regions were sized for.
    pub capacity: Capacity,
    /// Offsets and sizes of every region.
    pub layout: Layout,
}

/// One direction of the lockstep handshake: a sequence number and a "peer is asleep" flag, alone on a cache
/// line so the two directions never share one.
#[repr(C, align(64))]
#[derive(Debug, Default)]
pub struct SyncCell {
    /// Last published sequence number (wrapping).
    pub seq: AtomicU32,
    /// Non-zero while the reader is (about to be) blocked in `FUTEX_WAIT` on `seq`.
    pub waiting: AtomicU32,
}

/// Lifecycle words, shared by both processes.
#[repr(C, align(64))]
#[derive(Debug, Default)]
pub struct Lifecycle {
    /// One of [`sim_status`].
    pub sim_status: AtomicU32,
    /// Process id of the sim.
    pub sim_pid: AtomicU32,
    /// Bytes used in the launch region.
    pub launch_len: AtomicU32,
    /// Bytes used in the handshake region.
    pub handshake_len: AtomicU32,
    /// Bytes used in the error region.
    pub error_len: AtomicU32,
}

/// Sequence counters and lifecycle.
#[repr(C, align(64))]
#[derive(Debug, Default)]
pub struct Control {
    /// Written by the sim: a new state is ready (and, for seq 1, the handshake).
    pub state: SyncCell,
    /// Written by the policy process: a new command is ready.
    pub command: SyncCell,
    /// Status and lengths.
    pub lifecycle: Lifecycle,
}

/// Scalars published with every state.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateHeader {
    /// Control tick this state belongs to (0 = the state after load).
    pub tick: u64,
    /// MuJoCo `data.time` [s].
    pub time: f64,
    /// Wall time the sim spent in physics and rendering since load [s].
    pub sim_busy_s: f64,
    /// `nq`, `nv`, `nu`, `nbody`, `nsensordata` of the loaded model.
    pub nq: u32,
    /// Degrees of freedom.
    pub nv: u32,
    /// Actuators.
    pub nu: u32,
    /// Bodies, including the world body.
    pub nbody: u32,
    /// Sensor output scalars.
    pub nsensordata: u32,
    /// Bodies whose Jacobian is published, in launch-request order.
    pub njacobian: u32,
    /// Number of active contacts after the last step.
    pub ncon: u32,
    /// Cumulative count of MuJoCo warnings (instability, contact overflow, …) since load.
    pub warnings: u32,
    /// Tick at which the image regions were last rendered (`u64::MAX`: never).
    pub image_tick: u64,
}

/// Scalars sent with every command. Per-actuator arrays live in their own regions.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandHeader {
    /// Tick this command answers.
    pub tick: u64,
    /// Physics steps to take under this command (the control decimation), ≥ 1 unless QUIT.
    pub decimation: u32,
    /// Bit set of [`command_flags`].
    pub flags: u32,
    /// Free-joint pose for `SET_BASE_POSE`: x, y, z [m], qw, qx, qy, qz.
    pub base_pose: [f64; 7],
    /// Velocity added by `ADD_BASE_VELOCITY`: vx, vy, vz [m/s] (world), wx, wy, wz [rad/s] (base frame).
    pub base_velocity_delta: [f64; 6],
    /// Friction coefficient for `SET_FRICTION`.
    pub friction: f64,
}

const fn align_up(value: u64) -> u64 {
    value.div_ceil(ALIGN) * ALIGN
}

/// Lays regions one after another, each aligned.
struct Cursor {
    next: u64,
}

impl Cursor {
    fn take(&mut self, size: u64) -> Region {
        let region = Region {
            offset: self.next,
            size,
        };
        self.next = align_up(self.next + size);
        region
    }
}

const F64: u64 = size_of::<f64>() as u64;

impl Layout {
    /// Offsets of every region for `capacity`, and the total segment size.
    pub fn compute(capacity: &Capacity) -> (Layout, u64) {
        let c = capacity;
        let mut cursor = Cursor {
            next: align_up(size_of::<Header>() as u64),
        };
        let pixels = u64::from(c.image_width) * u64::from(c.image_height);
        let layout = Layout {
            control: cursor.take(size_of::<Control>() as u64),
            launch: cursor.take(u64::from(c.launch_bytes)),
            handshake: cursor.take(u64::from(c.handshake_bytes)),
            error: cursor.take(u64::from(c.error_bytes)),
            state_header: cursor.take(size_of::<StateHeader>() as u64),
            qpos: cursor.take(F64 * u64::from(c.max_nq)),
            qvel: cursor.take(F64 * u64::from(c.max_nv)),
            qfrc_bias: cursor.take(F64 * u64::from(c.max_nv)),
            actuator_force: cursor.take(F64 * u64::from(c.max_nu)),
            sensordata: cursor.take(F64 * u64::from(c.max_nsensordata)),
            xpos: cursor.take(F64 * 3 * u64::from(c.max_nbody)),
            xquat: cursor.take(F64 * 4 * u64::from(c.max_nbody)),
            body_jacobian: cursor
                .take(F64 * 3 * u64::from(c.max_nv) * u64::from(c.max_jacobian_bodies)),
            command_header: cursor.take(size_of::<CommandHeader>() as u64),
            q_target: cursor.take(F64 * u64::from(c.max_nu)),
            dq_target: cursor.take(F64 * u64::from(c.max_nu)),
            kp: cursor.take(F64 * u64::from(c.max_nu)),
            kd: cursor.take(F64 * u64::from(c.max_nu)),
            tau_ff: cursor.take(F64 * u64::from(c.max_nu)),
            rgb: cursor.take(3 * pixels),
            depth: cursor.take(size_of::<f32>() as u64 * pixels),
        };
        (layout, cursor.next)
    }

    /// Every region with its name, in segment order (for validation messages and layout reports).
    pub fn fields(&self) -> [(&'static str, Region); 21] {
        [
            ("control", self.control),
            ("launch", self.launch),
            ("handshake", self.handshake),
            ("error", self.error),
            ("state_header", self.state_header),
            ("qpos", self.qpos),
            ("qvel", self.qvel),
            ("qfrc_bias", self.qfrc_bias),
            ("actuator_force", self.actuator_force),
            ("sensordata", self.sensordata),
            ("xpos", self.xpos),
            ("xquat", self.xquat),
            ("body_jacobian", self.body_jacobian),
            ("command_header", self.command_header),
            ("q_target", self.q_target),
            ("dq_target", self.dq_target),
            ("kp", self.kp),
            ("kd", self.kd),
            ("tau_ff", self.tau_ff),
            ("rgb", self.rgb),
            ("depth", self.depth),
        ]
    }
}

impl Header {
    /// The header a creator writes for `capacity`.
    pub fn new(capacity: Capacity) -> Header {
        let (layout, total_size) = Layout::compute(&capacity);
        Header {
            magic: MAGIC,
            protocol_version: PROTOCOL_VERSION,
            header_size: size_of::<Header>() as u32,
            total_size,
            capacity,
            layout,
        }
    }

    /// Checks a header found in a mapping of `mapped_size` bytes against what this build computes.
    pub fn validate(&self, mapped_size: u64) -> Result<(), HeaderProblem> {
        if self.magic != MAGIC {
            return Err(HeaderProblem::Magic { found: self.magic });
        }
        if self.protocol_version != PROTOCOL_VERSION {
            return Err(HeaderProblem::Version {
                found: self.protocol_version,
                expected: PROTOCOL_VERSION,
            });
        }
        if self.header_size != size_of::<Header>() as u32 {
            return Err(HeaderProblem::HeaderSize {
                found: self.header_size,
                expected: size_of::<Header>() as u32,
            });
        }
        let (layout, total_size) = Layout::compute(&self.capacity);
        if self.total_size != total_size || mapped_size < total_size {
            return Err(HeaderProblem::TotalSize {
                header: self.total_size,
                computed: total_size,
                mapped: mapped_size,
            });
        }
        for ((name, found), (_, expected)) in self.layout.fields().iter().zip(layout.fields()) {
            if *found != expected {
                return Err(HeaderProblem::Region {
                    name,
                    found: *found,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// Why a header was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeaderProblem {
    /// The first eight bytes are not [`MAGIC`].
    Magic { found: [u8; 8] },
    /// The creator speaks another protocol version.
    Version { found: u32, expected: u32 },
    /// The creator's header struct has another size.
    HeaderSize { found: u32, expected: u32 },
    /// The stated, computed and mapped sizes disagree.
    TotalSize {
        header: u64,
        computed: u64,
        mapped: u64,
    },
    /// A region's offset or size differs from what this build computes.
    Region {
        name: &'static str,
        found: Region,
        expected: Region,
    },
}

impl core::fmt::Display for HeaderProblem {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            HeaderProblem::Magic { found } => write!(
                f,
                "not a gaitgap segment: magic is {found:02x?}, expected {MAGIC:02x?} (\"GAITGAP1\")"
            ),
            HeaderProblem::Version { found, expected } => write!(
                f,
                "protocol version mismatch: the segment speaks version {found}, this build speaks version \
                 {expected}; rebuild both sides from one checkout (`./gaitgap setup`)"
            ),
            HeaderProblem::HeaderSize { found, expected } => write!(
                f,
                "header size mismatch: segment says {found} bytes, this build expects {expected}; rebuild both \
                 sides from one checkout (`./gaitgap setup`)"
            ),
            HeaderProblem::TotalSize {
                header,
                computed,
                mapped,
            } => write!(
                f,
                "segment size mismatch: header says {header} bytes, its capacities need {computed}, {mapped} are \
                 mapped"
            ),
            HeaderProblem::Region {
                name,
                found,
                expected,
            } => write!(
                f,
                "region `{name}` mismatch: segment has offset {} size {}, this build computes offset {} size {}",
                found.offset, found.size, expected.offset, expected.size
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_are_aligned_disjoint_and_in_bounds() {
        let capacity = Capacity {
            image_width: 64,
            image_height: 48,
            ..Capacity::default()
        };
        let (layout, total) = Layout::compute(&capacity);
        let mut end = size_of::<Header>() as u64;
        for (name, region) in layout.fields() {
            assert_eq!(region.offset % ALIGN, 0, "{name} not aligned");
            assert!(region.offset >= end, "{name} overlaps its predecessor");
            end = region.offset + region.size;
        }
        assert!(end <= total);
    }

    #[test]
    fn validate_accepts_own_header_and_names_the_problem() {
        let header = Header::new(Capacity::default());
        assert_eq!(header.validate(header.total_size), Ok(()));
        let mut wrong = header;
        wrong.protocol_version = 99;
        let message = wrong.validate(header.total_size).unwrap_err().to_string();
        assert!(
            message.contains("version 99")
                && message.contains(&format!("version {PROTOCOL_VERSION}"))
        );
        let mut wrong = header;
        wrong.magic = *b"NOTGAIT!";
        assert!(matches!(
            wrong.validate(header.total_size),
            Err(HeaderProblem::Magic { .. })
        ));
        assert!(matches!(
            header.validate(header.total_size - 1),
            Err(HeaderProblem::TotalSize { .. })
        ));
    }
}
