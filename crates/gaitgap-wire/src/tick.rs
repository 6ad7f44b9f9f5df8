//! The scalars that cross the bridge every control tick: the sim's [`StateHeader`] and the policy process's
//! [`CommandHeader`]. Per-model and per-actuator arrays live in their own regions (see [`crate::Layout`]).
//!
//! Both records are declared once, as a list of named fields in [`tick_records!`]. This crate expands the list
//! into the `#[repr(C)]` structs; the `gaitgap_bridge` extension expands the same list into Python classes with
//! one attribute per field. So each side reads and writes the records by name, and a field added to the list
//! reaches Python without another edit to the bindings.

use core::mem::{offset_of, size_of};

/// Calls `$callback!` once per per-tick record with its doc comment, its name and its fields
/// (`/// doc` `name: type`), in wire order. The one list of the records' fields.
#[macro_export]
macro_rules! tick_records {
    ($callback:ident) => {
        $callback! {
            /// Scalars the sim publishes with every state.
            StateHeader {
                /// Control tick this state belongs to (0 = the state after load).
                tick: u64,
                /// MuJoCo `data.time` [s].
                time: f64,
                /// Wall time the sim spent in physics and rendering since load [s].
                sim_busy_s: f64,
                /// Generalised positions of the loaded model (`nq`).
                nq: u32,
                /// Degrees of freedom (`nv`).
                nv: u32,
                /// Actuators (`nu`).
                nu: u32,
                /// Bodies, including the world body (`nbody`).
                nbody: u32,
                /// Sensor output scalars (`nsensordata`).
                nsensordata: u32,
                /// Bodies whose Jacobian is published, in launch-request order.
                njacobian: u32,
                /// Number of active contacts after the last step.
                ncon: u32,
                /// Cumulative count of MuJoCo warnings (instability, contact overflow, …) since load.
                warnings: u32,
                /// Tick at which the image regions were last rendered (`u64::MAX`: never).
                image_tick: u64,
            }
        }
        $callback! {
            /// Scalars the policy process sends with every command.
            CommandHeader {
                /// Tick this command answers.
                tick: u64,
                /// Physics steps to take under this command (the control decimation), ≥ 1 unless QUIT; 0 renders
                /// without stepping.
                decimation: u32,
                /// Bit set of `command_flags`.
                flags: u32,
                /// Free-joint pose for `SET_BASE_POSE`: x, y, z [m], qw, qx, qy, qz.
                base_pose: [f64; 7],
                /// Velocity added by `ADD_BASE_VELOCITY`: vx, vy, vz [m/s] (world), wx, wy, wz [rad/s] (base frame).
                base_velocity_delta: [f64; 6],
                /// Friction coefficient for `SET_FRICTION`.
                friction: f64,
            }
        }
    };
}

/// One field of a per-tick record: where it lies in the record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Field {
    /// The field's name, the same on both sides.
    pub name: &'static str,
    /// Byte offset in the record.
    pub offset: usize,
    /// Size in bytes.
    pub size: usize,
}

macro_rules! wire_record {
    ($(#[$meta:meta])* $name:ident { $( $(#[$field_meta:meta])* $field:ident : $ty:ty ),* $(,)? }) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty, )*
        }

        impl $name {
            /// Every field with its offset and size, in wire order.
            pub const FIELDS: &'static [Field] = &[
                $( Field { name: stringify!($field), offset: offset_of!($name, $field), size: size_of::<$ty>() }, )*
            ];
        }
    };
}

tick_records!(wire_record);

/// Both records by region name, for layout reports.
pub const RECORDS: [(&str, &[Field]); 2] = [
    ("state_header", StateHeader::FIELDS),
    ("command_header", CommandHeader::FIELDS),
];

/// Command flags (bits of [`CommandHeader::flags`]).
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
    /// Start a new episode on the loaded model: everything a fresh sim would have, with the base at
    /// `base_pose[0..3]` = (x [m], y [m], heading [rad]); sim time restarts at 0 and no step is taken.
    pub const RESET_EPISODE: u32 = 1 << 6;

    /// Every flag with its name, for bindings.
    pub const NAMED: [(&str, u32); 7] = [
        ("QUIT", QUIT),
        ("RESET_HOME", RESET_HOME),
        ("SET_BASE_POSE", SET_BASE_POSE),
        ("ADD_BASE_VELOCITY", ADD_BASE_VELOCITY),
        ("RENDER", RENDER),
        ("SET_FRICTION", SET_FRICTION),
        ("RESET_EPISODE", RESET_EPISODE),
    ];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_tile_each_record_in_declaration_order() {
        for (record, fields, size) in [
            ("state", StateHeader::FIELDS, size_of::<StateHeader>()),
            ("command", CommandHeader::FIELDS, size_of::<CommandHeader>()),
        ] {
            let mut end = 0;
            for field in fields {
                assert!(field.offset >= end, "{record}.{} overlaps", field.name);
                end = field.offset + field.size;
            }
            assert!(end <= size, "{record} fields run past the struct");
        }
        let time = StateHeader::FIELDS
            .iter()
            .find(|f| f.name == "time")
            .expect("time");
        assert_eq!((time.offset, time.size), (8, 8));
        assert_eq!(
            CommandHeader::FIELDS.last().map(|f| f.name),
            Some("friction")
        );
    }

    #[test]
    fn flags_are_distinct_bits() {
        let all = command_flags::NAMED.iter().fold(0u32, |seen, (name, bit)| {
            assert_eq!(bit.count_ones(), 1, "{name}");
            assert_eq!(seen & bit, 0, "{name} reuses a bit");
            seen | bit
        });
        assert_eq!(all.count_ones() as usize, command_flags::NAMED.len());
    }
}
