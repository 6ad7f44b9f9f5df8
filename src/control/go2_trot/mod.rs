//! Go2 kinematic trot: a gait clock, Raibert foot placement, analytic leg inverse kinematics and joint PD with
//! stance gravity feed-forward, behind [`Locomotion`](crate::control::Locomotion).
//!
//! One control tick, in order:
//!
//! 1. [`BaseReference`] integrates the commanded velocity into a desired base pose (height fixed, level, clamped
//!    close to the measured pose so that the stance legs push the base along instead of fighting it).
//! 2. [`GaitClock`] says which legs stand and which swing (trot: FR + RL, then FL + RR).
//! 3. A stance foot stays where it touched down; a swing foot follows [`SwingTrajectory`] from lift-off to the
//!    touchdown point chosen by [`RaibertPlacement`].
//! 4. Each foot target, expressed in the desired base frame, goes through [`LegGeometry::inverse`] to joint
//!    targets; the sim's joint PD tracks them, and stance legs add `τ = Jᵀ (0, 0, −f)` with `f` their share of
//!    the robot's weight.
//!
//! No contact sensing: stance and swing switch on time alone. Flat ground is assumed (the base height and the
//! stance foot height are world z values). Configuration: `robots/go2/trot.toml`, see [`Go2TrotConfig`].

pub mod base_reference;
pub mod config;
pub mod controller;
pub mod error;
pub mod foot_placement;
pub mod gait_clock;
pub mod leg;
pub mod leg_kinematics;
pub mod swing_trajectory;

pub use base_reference::BaseReference;
pub use config::{
    BaseConfig, GainsConfig, GaitConfig, Go2TrotConfig, PlacementConfig, SwingConfig,
};
pub use controller::Go2Trot;
pub use error::Go2TrotError;
pub use foot_placement::RaibertPlacement;
pub use gait_clock::{ContactPhase, GaitClock};
pub use leg::{Leg, Side};
pub use leg_kinematics::{LegAngles, LegGeometry};
pub use swing_trajectory::SwingTrajectory;
