//! Where everything lies in a segment: the [`Header`] (magic, version, capacities, the offset and size of every
//! region), then the [`Control`] block, then 64-byte aligned data regions whose sizes follow from the
//! [`Capacity`]. All numbers are native little-endian `u32`/`u64`/`f64`; quaternions are MuJoCo's `(w, x, y, z)`.

use core::mem::size_of;

use crate::control::Control;
use crate::error::HeaderProblem;
use crate::tick::{CommandHeader, StateHeader};

/// First eight bytes of every segment.
pub const MAGIC: [u8; 8] = *b"GAITGAP1";
/// Bumped whenever any struct or region of the wire changes meaning or place.
/// 2: the wire moved into its own crate; the per-tick records are exchanged with the sim by field name.
pub const PROTOCOL_VERSION: u32 = 2;
/// Alignment of every region (one cache line).
pub const ALIGN: u64 = 64;

/// Declares a `#[repr(C)]` struct whose fields share one type, with `fields()` listing them by name in declaration
/// order (for validation messages and reports), so that the list cannot drift from the struct.
macro_rules! named_fields {
    ($(#[$meta:meta])* pub struct $name:ident: $ty:ty { $( $(#[$field_meta:meta])* $field:ident ),* $(,)? }) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty, )*
        }

        impl $name {
            /// Every field with its name, in declaration order (the segment's order, for regions).
            pub fn fields(&self) -> [(&'static str, $ty); { [$(stringify!($field)),*].len() }] {
                [$( (stringify!($field), self.$field) ),*]
            }
        }
    };
}

named_fields! {
    /// Maximum model sizes a segment can carry. Written in the header; the sim refuses a model that does not fit.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub struct Capacity: u32 {
        /// Maximum `nq` (generalised positions).
        max_nq,
        /// Maximum `nv` (degrees of freedom).
        max_nv,
        /// Maximum `nu` (actuators).
        max_nu,
        /// Maximum `nbody` (including the world body).
        max_nbody,
        /// Maximum `nsensordata` (sensor output scalars).
        max_nsensordata,
        /// Maximum number of bodies whose translational Jacobian is published every tick.
        max_jacobian_bodies,
        /// Bytes reserved for the launch request (JSON).
        launch_bytes,
        /// Bytes reserved for the handshake (JSON).
        handshake_bytes,
        /// Bytes reserved for the sim's fatal error text.
        error_bytes,
        /// Camera image width [px] (0: no image regions).
        image_width,
        /// Camera image height [px] (0: no image regions).
        image_height,
        /// Padding; always zero.
        reserved,
    }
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

named_fields! {
    /// Offsets and sizes of every region. Computed by [`Layout::compute`] and stored in the header, so the
    /// attaching side can check that it computes the same thing.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
    pub struct Layout: Region {
        /// [`Control`] block.
        control,
        /// Launch request, JSON, written by the policy process before it spawns the sim.
        launch,
        /// Handshake, JSON, written once by the sim after the model is compiled.
        handshake,
        /// Fatal error text, UTF-8, written by the sim.
        error,
        /// [`StateHeader`].
        state_header,
        /// `qpos` [f64; max_nq].
        qpos,
        /// `qvel` [f64; max_nv].
        qvel,
        /// `qfrc_bias` [f64; max_nv]: gravity, Coriolis and centrifugal forces.
        qfrc_bias,
        /// `actuator_force` [f64; max_nu]: torque applied by each actuator on the last physics step.
        actuator_force,
        /// `sensordata` [f64; max_nsensordata].
        sensordata,
        /// `xpos` [f64; 3 · max_nbody]: body frame origins in the world.
        xpos,
        /// `xquat` [f64; 4 · max_nbody]: body orientations in the world (w, x, y, z).
        xquat,
        /// Translational Jacobians [f64; max_jacobian_bodies · 3 · max_nv], row-major 3 × nv each.
        body_jacobian,
        /// [`CommandHeader`].
        command_header,
        /// Target joint position per actuator [f64; max_nu] (rad).
        q_target,
        /// Target joint velocity per actuator [f64; max_nu] (rad/s).
        dq_target,
        /// Position gain per actuator [f64; max_nu] (N·m/rad).
        kp,
        /// Velocity gain per actuator [f64; max_nu] (N·m·s/rad).
        kd,
        /// Feed-forward torque per actuator [f64; max_nu] (N·m).
        tau_ff,
        /// RGB image [u8; 3 · w · h], row-major, top row first.
        rgb,
        /// Metric depth image [f32; w · h] (m).
        depth,
    }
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

// Saturating, like every size below: a hostile header's capacities then need u64::MAX bytes, which no mapping
// has, so validation refuses them instead of wrapping to a small size whose regions lie outside the mapping.
const fn align_up(value: u64) -> u64 {
    value.div_ceil(ALIGN).saturating_mul(ALIGN)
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
        self.next = align_up(self.next.saturating_add(size));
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
        let pixels = u64::from(c.image_width).saturating_mul(u64::from(c.image_height));
        let layout = Layout {
            control: cursor.take(size_of::<Control>() as u64),
            launch: cursor.take(u64::from(c.launch_bytes)),
            handshake: cursor.take(u64::from(c.handshake_bytes)),
            error: cursor.take(u64::from(c.error_bytes)),
            state_header: cursor.take(size_of::<StateHeader>() as u64),
            qpos: cursor.take(F64.saturating_mul(u64::from(c.max_nq))),
            qvel: cursor.take(F64.saturating_mul(u64::from(c.max_nv))),
            qfrc_bias: cursor.take(F64.saturating_mul(u64::from(c.max_nv))),
            actuator_force: cursor.take(F64.saturating_mul(u64::from(c.max_nu))),
            sensordata: cursor.take(F64.saturating_mul(u64::from(c.max_nsensordata))),
            xpos: cursor.take(F64.saturating_mul(3 * u64::from(c.max_nbody))),
            xquat: cursor.take(F64.saturating_mul(4 * u64::from(c.max_nbody))),
            body_jacobian: cursor.take(
                F64.saturating_mul(3 * u64::from(c.max_nv))
                    .saturating_mul(u64::from(c.max_jacobian_bodies)),
            ),
            command_header: cursor.take(size_of::<CommandHeader>() as u64),
            q_target: cursor.take(F64.saturating_mul(u64::from(c.max_nu))),
            dq_target: cursor.take(F64.saturating_mul(u64::from(c.max_nu))),
            kp: cursor.take(F64.saturating_mul(u64::from(c.max_nu))),
            kd: cursor.take(F64.saturating_mul(u64::from(c.max_nu))),
            tau_ff: cursor.take(F64.saturating_mul(u64::from(c.max_nu))),
            rgb: cursor.take(pixels.saturating_mul(3)),
            depth: cursor.take(pixels.saturating_mul(size_of::<f32>() as u64)),
        };
        (layout, cursor.next)
    }

    /// The region called `name` (as in [`Layout::fields`]).
    pub fn region(&self, name: &str) -> Option<Region> {
        self.fields()
            .into_iter()
            .find_map(|(n, region)| (n == name).then_some(region))
    }

    /// The name of `region`, for messages (empty regions at one offset are told apart by nothing; the first wins).
    pub fn name_of(&self, region: Region) -> &'static str {
        self.fields()
            .into_iter()
            .find_map(|(name, r)| (r == region).then_some(name))
            .unwrap_or("unknown")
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

    /// Version and struct sizes by name, as both sides report them (`gaitgap layout --json`, `layout_report()`),
    /// so a test can compare the two builds.
    pub fn summary(&self) -> [(&'static str, u64); 6] {
        [
            ("protocol_version", u64::from(self.protocol_version)),
            ("header_size", u64::from(self.header_size)),
            ("total_size", self.total_size),
            ("state_header_size", size_of::<StateHeader>() as u64),
            ("command_header_size", size_of::<CommandHeader>() as u64),
            ("control_size", size_of::<Control>() as u64),
        ]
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
    fn regions_are_found_by_name_and_named_by_place() {
        let (layout, _) = Layout::compute(&Capacity::default());
        assert_eq!(layout.region("xquat"), Some(layout.xquat));
        assert_eq!(layout.region("no_such_region"), None);
        assert_eq!(layout.name_of(layout.tau_ff), "tau_ff");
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
        let mut wrong = header;
        wrong.layout.kd.offset += ALIGN;
        let message = wrong.validate(header.total_size).unwrap_err().to_string();
        assert!(message.contains("region `kd`"), "{message}");
    }

    mod hostile {
        use proptest::prelude::*;

        use super::*;

        fn capacity() -> impl Strategy<Value = Capacity> {
            // Either sizes a real model has, or anything a corrupt header holds.
            let field = prop_oneof![0u32..4096, any::<u32>()];
            prop::array::uniform12(field).prop_map(|c| Capacity {
                max_nq: c[0],
                max_nv: c[1],
                max_nu: c[2],
                max_nbody: c[3],
                max_nsensordata: c[4],
                max_jacobian_bodies: c[5],
                launch_bytes: c[6],
                handshake_bytes: c[7],
                error_bytes: c[8],
                image_width: c[9],
                image_height: c[10],
                reserved: c[11],
            })
        }

        proptest! {
            #![proptest_config(ProptestConfig { cases: 4000, failure_persistence: None, ..ProptestConfig::default() })]

            /// Before sizes saturated, capacities near u32::MAX wrapped the layout to a small total whose regions
            /// lay outside it, and the header validated.
            #[test]
            fn a_header_validates_only_where_every_region_lies_inside_the_mapping(
                capacity in capacity(),
                mapped in prop_oneof![0u64..(64 << 20), any::<u64>()],
            ) {
                let header = Header::new(capacity);
                match header.validate(mapped) {
                    Ok(()) => {
                        for (name, region) in header.layout.fields() {
                            prop_assert!(
                                region.offset.checked_add(region.size).is_some_and(|end| end <= mapped),
                                "{} {:?} outside {}", name, region, mapped
                            );
                        }
                    }
                    Err(problem) => prop_assert!(!problem.to_string().is_empty()),
                }
            }
        }
    }
}
