//! H1 capture-point (DCM) stepping: LIPM footholds from the predicted capture point, a fixed step time, swing
//! trajectories, analytic leg IK with a level pelvis at fixed height, and stiff joint PD with gravity and
//! stance-contact feed-forward (capture point: Pratt 2006; DCM offsets: Englsberger 2015).
//!
//! Timeline after [`Locomotion::reset`]:
//! 1. **Settle** (`settle_time_s`, double support): both feet stay where they are (the `home` keyframe's wide
//!    stance); the pelvis is lowered to `pelvis_height_m` above the ankles and shifted so that the COM comes to rest
//!    where the first step (right stance) puts the left foot back where it stands laterally (part-way towards the
//!    right foot); sagittally the COM stays. The DCM rule then narrows the stance to `step_width_m` within two
//!    steps. The velocity command is held at zero meanwhile. In double support each foot's load is taken where the
//!    COM is (ankle strategy), in single support at the CoP reference.
//! 2. **Stepping** for ever: single support of `step_time_s` each, switched on time. A zero command steps in place
//!    (an H1 cannot stand still on stiff PD: its 40 N·m pitch-only ankles cannot hold a push).
//!
//! Each tick: the ramped command integrates the walking heading; the swing foot heads for the foothold of
//! [`FootholdRule`]; the stance foot stays fixed in the world with its touchdown yaw; the legs are solved by
//! [`LegGeometry::inverse`] in a level pelvis frame at the measured pelvis xy and yaw and a fixed height, the hip
//! yaw turning each foot to its yaw relative to the walking heading (feet store their measured yaw at touchdown);
//! torques are `kp (q* − q) − kd q̇ + bias − Jᵀ(0, 0, M g)` (the last on stance legs only, with the force taken
//! `stance_load_ahead_m` ahead of the ankle, default at the ankle), applied by the sim; the hip roll has its own,
//! stiffer gains, because it alone holds the pelvis level over the stance foot (the ankle cannot roll). Footholds keep at least
//! `min_step_width_m` laterally from the stance ankle so the feet never cross.
//! `update` does not allocate.

pub mod capture_point;
pub mod command_limits;
pub mod config;
pub mod error;
pub mod leg_kinematics;
pub mod swing;

use nalgebra::{Rotation2, Rotation3, Vector2, Vector3};

use capture_point::com_velocity_for_base_twist;
pub use capture_point::{FootholdInput, FootholdRule, Lipm};
pub use command_limits::CommandLimits;
pub use config::{H1DcmConfig, UpperBodyJoint};
pub use error::H1DcmError;
pub use leg_kinematics::{LegAngles, LegGeometry, Side};
pub use swing::SwingTrajectory;

use crate::control::{CommandRamp, Locomotion, VelocityCommand};
use crate::math::wrap_angle;
use crate::robot::{JointCommand, Robot, RobotState};

/// Positions of the pitch joints (hip pitch, knee, ankle) in [`LegAngles::JOINTS`].
const PITCH_JOINTS: [usize; 3] = [2, 3, 4];

/// Position of the hip yaw joint in [`LegAngles::JOINTS`].
const HIP_YAW: usize = 0;

/// Position of the hip roll joint in [`LegAngles::JOINTS`].
const HIP_ROLL: usize = 1;

/// Heel and toe of the H1 sole relative to the ankle, a little inside the contact capsules [m].
const SOLE_X: [f64; 2] = [-0.04, 0.14];

/// Slack when comparing accumulated step time with the step duration [s].
const TIME_EPSILON: f64 = 1e-9;

/// Map indices and limits of one leg's five joints, in [`LegAngles::JOINTS`] order.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LegJoints {
    index: [usize; 5],
    range: [[f64; 2]; 5],
}

/// What one leg should do this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LegTarget {
    /// Ankle position in the world [m].
    ankle_in_world: Vector3<f64>,
    /// Foot yaw in the world [rad].
    foot_yaw: f64,
    /// Share of the robot's weight this foot carries (0 swing, 1 single support, by COM position in double
    /// support).
    support_share: f64,
    /// Where the foot's load acts, ahead of the ankle along the foot [m].
    load_ahead: f64,
}

/// Where the controller is in its timeline.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Double support after a reset.
    Settling {
        /// Time since reset [s].
        elapsed: f64,
        /// Measured pelvis xy at reset [m].
        pelvis_start: Vector2<f64>,
        /// Planned pelvis xy displacement over the settle [m].
        pelvis_shift: Vector2<f64>,
        /// Measured pelvis height above the ankles at reset [m].
        start_height: f64,
    },
    /// Alternating single support.
    Stepping,
}

/// The H1 DCM stepping controller.
#[derive(Clone, Debug)]
pub struct H1Dcm {
    config: H1DcmConfig,
    legs: [LegJoints; 2],
    upper_body: Vec<(usize, UpperBodyJoint)>,
    /// Robot weight M g [N].
    weight: f64,
    gravity: f64,
    rule: FootholdRule,
    ramp: CommandRamp,
    initialised: bool,
    phase: Phase,
    /// Support foot.
    stance: Side,
    /// Time since the last support switch [s].
    step_elapsed: f64,
    /// Held (stance) or last touchdown ankle positions in the world [m].
    feet: [Vector3<f64>; 2],
    /// Held or last touchdown foot yaws [rad].
    foot_yaw: [f64; 2],
    swing: SwingTrajectory,
    /// Heading the swing foot will touch down with [rad].
    touchdown_yaw: f64,
    /// Walking heading (desired pelvis yaw), integrated from the command [rad].
    heading: f64,
    /// Accumulated COM drift ∫(v − v*) dt in the heading frame [m].
    drift: Vector2<f64>,
    steps: u64,
}

impl H1Dcm {
    /// Binds `config` to `robot`: leg and upper-body joints by name, feet must be `[left, right]`.
    pub fn new(config: H1DcmConfig, robot: &Robot) -> Result<H1Dcm, H1DcmError> {
        config.validate()?;
        let foot_names: Vec<&str> = robot.config.feet.iter().map(|f| f.name.as_str()).collect();
        if foot_names != ["left", "right"] {
            return Err(H1DcmError::Feet {
                found: foot_names.into_iter().map(str::to_string).collect(),
            });
        }
        let mut legs = [LegJoints {
            index: [0; 5],
            range: [[0.0; 2]; 5],
        }; 2];
        let mut is_leg = vec![false; robot.joints.len()];
        for side in Side::BOTH {
            for (k, joint) in LegAngles::JOINTS.iter().enumerate() {
                let index = robot.joints.index(&format!("{}{joint}", side.prefix()))?;
                legs[side.index()].index[k] = index;
                legs[side.index()].range[k] = robot.joints.joints()[index].range;
                is_leg[index] = true;
            }
        }
        let mut upper_body = Vec::with_capacity(config.upper_body.len());
        for (name, gains) in &config.upper_body {
            let index = robot.joints.index(name)?;
            if is_leg[index] {
                return Err(H1DcmError::LegJointInUpperBody {
                    joint: name.clone(),
                });
            }
            upper_body.push((index, *gains));
        }
        for (index, joint) in robot.joints.joints().iter().enumerate() {
            if !is_leg[index] && !upper_body.iter().any(|&(i, _)| i == index) {
                return Err(H1DcmError::UndrivenJoint {
                    joint: joint.name.clone(),
                });
            }
        }
        let gravity = -robot.model.gravity[2];
        let rule = FootholdRule {
            lipm: Lipm::new(config.pelvis_height_m, gravity),
            step_time_s: config.step_time_s,
            step_width_m: config.step_width_m,
            cop_offset_m: config.cop_offset_m,
            raibert_gain_s: config.raibert_gain_s,
            lateral_raibert_gain_s: config.lateral_raibert_gain_s,
            integral_gain: config.integral_gain,
            step_length_scale: config.step_length_scale,
            backward_step_length_scale: config.backward_step_length_scale,
            lateral_step_length_scale: config.lateral_step_length_scale,
        };
        let ramp = CommandRamp::new(config.accel_limit_m_s2, config.yaw_accel_limit_rad_s2);
        Ok(H1Dcm {
            legs,
            upper_body,
            weight: robot.model.total_mass * gravity,
            gravity,
            rule,
            ramp,
            initialised: false,
            phase: Phase::Stepping,
            stance: Side::Right,
            step_elapsed: 0.0,
            feet: [Vector3::zeros(); 2],
            foot_yaw: [0.0; 2],
            swing: SwingTrajectory {
                lift_off: Vector3::zeros(),
                lift_off_yaw: 0.0,
                height: config.step_height_m,
            },
            touchdown_yaw: 0.0,
            heading: 0.0,
            drift: Vector2::zeros(),
            steps: 0,
            config,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &H1DcmConfig {
        &self.config
    }

    /// LIPM natural frequency ω used for the footholds [1/s] (set at each reset from the measured COM height).
    pub fn omega(&self) -> f64 {
        self.rule.lipm.omega()
    }

    /// Whether the settle is over and the robot is stepping.
    pub fn is_stepping(&self) -> bool {
        self.phase == Phase::Stepping
    }

    /// Support switches since the last reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The current support foot.
    pub fn stance(&self) -> Side {
        self.stance
    }

    /// Weight shares of the feet in double support, from where the COM lies between them (static balance).
    fn double_support_shares(&self, state: &RobotState) -> [f64; 2] {
        let heading_from_world = Rotation2::new(-self.heading);
        let left = (heading_from_world * self.feet[Side::Left.index()].xy()).y;
        let right = (heading_from_world * self.feet[Side::Right.index()].xy()).y;
        let com = (heading_from_world * state.com_in_world.xy()).y;
        let left_share = if left - right > 1e-3 {
            ((com - right) / (left - right)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        [left_share, 1.0 - left_share]
    }

    /// How far the COM is ahead of each ankle along the walking heading, limited to the sole [m]: where a foot's
    /// load acts when standing still.
    fn com_ahead_of_feet(&self, state: &RobotState) -> [f64; 2] {
        let heading_from_world = Rotation2::new(-self.heading);
        let com = heading_from_world * state.com_in_world.xy();
        let ahead = |foot: &Vector3<f64>| {
            (com.x - (heading_from_world * foot.xy()).x).clamp(SOLE_X[0], SOLE_X[1])
        };
        [ahead(&self.feet[0]), ahead(&self.feet[1])]
    }

    /// Starts the first single support: right stance, left foot lifting from where it stands.
    fn start_stepping(&mut self) {
        self.phase = Phase::Stepping;
        self.stance = Side::Right;
        self.step_elapsed = 0.0;
        let swing = self.stance.other().index();
        self.swing.lift_off = self.feet[swing];
        self.swing.lift_off_yaw = self.foot_yaw[swing];
        self.touchdown_yaw = self.heading;
    }

    /// Support switch: the swing foot lands where it is measured, never below the old stance ankle, and with the
    /// yaw it is measured to have; the old stance foot lifts off from its measured yaw.
    ///
    /// Measured, not planned, yaws: a foot lands turned by whatever yaw error the pelvis had at touchdown, and a
    /// stance foot can twist on the ground. With the planned yaw stored, the stance hip yaw held the pelvis off
    /// the walking heading by that error for the whole step, the errors carried from step to step and, in the
    /// oracle's F/L/R episodes, grew into 10–30° per step of stance-foot spin and falls (robots/h1/NOTES-dcm.md).
    fn switch_support(&mut self, state: &RobotState) {
        let landed = self.stance.other();
        let old_stance = self.stance;
        let mut touchdown = state.feet[landed.index()].pos_in_world;
        touchdown.z = touchdown.z.min(self.feet[old_stance.index()].z);
        self.feet[landed.index()] = touchdown;
        self.foot_yaw[landed.index()] = self.measured_foot_yaw(state, landed, self.touchdown_yaw);
        self.stance = landed;
        self.step_elapsed = 0.0;
        self.swing.lift_off = state.feet[old_stance.index()].pos_in_world;
        self.swing.lift_off_yaw =
            self.measured_foot_yaw(state, old_stance, self.foot_yaw[old_stance.index()]);
        self.steps += 1;
    }

    /// Yaw of `side`'s sole in the world from the measured pelvis orientation and leg joints [rad], unwrapped to
    /// within π of `near` (footholds and the swing blend use unwrapped yaws).
    fn measured_foot_yaw(&self, state: &RobotState, side: Side, near: f64) -> f64 {
        let leg = &self.legs[side.index()];
        let q = |k: usize| state.q[leg.index[k]];
        let angles = LegAngles {
            hip_yaw: q(HIP_YAW),
            hip_roll: q(HIP_ROLL),
            hip_pitch: q(PITCH_JOINTS[0]),
            knee: q(PITCH_JOINTS[1]),
            ankle: q(PITCH_JOINTS[2]),
        };
        let toe =
            state.world_from_base.rotation * (LegGeometry::sole_in_pelvis(&angles) * Vector3::x());
        near + wrap_angle(toe.y.atan2(toe.x) - near)
    }

    /// One stepping tick: returns the ankle targets, foot yaws and pelvis target in the world.
    fn plan_step(
        &mut self,
        state: &RobotState,
        command: VelocityCommand,
        dt: f64,
    ) -> ([Vector3<f64>; 2], [f64; 2], Vector3<f64>) {
        self.step_elapsed += dt;
        if self.step_elapsed + TIME_EPSILON >= self.config.step_time_s {
            self.switch_support(state);
        }
        self.heading += command.wz * dt;
        let time_left = (self.config.step_time_s - self.step_elapsed).max(0.0);
        self.touchdown_yaw = self.heading + command.wz * time_left;

        let stance = self.stance.index();
        let swing_side = self.stance.other();
        let heading_from_world = Rotation2::new(-self.heading);
        let com_vel = state.com_vel_in_world.xy();
        let com_from_base = heading_from_world * (state.com_in_world.xy() - state.base_pos().xy());
        let vel_cmd = com_velocity_for_base_twist(
            Vector2::new(command.vx, command.vy),
            command.wz,
            com_from_base,
        );
        let com_vel_in_heading = heading_from_world * com_vel;
        let limit = self.config.max_drift_m;
        self.drift += (com_vel_in_heading - vel_cmd) * dt;
        self.drift = self.drift.map(|d| d.clamp(-limit, limit));
        let input = FootholdInput {
            stance_ankle: self.feet[stance].xy(),
            heading: self.heading,
            dcm: self.rule.lipm.dcm(state.com_in_world.xy(), com_vel),
            time_left,
            vel_cmd,
            com_vel: com_vel_in_heading,
            drift: self.drift,
            swing_sign: swing_side.sign(),
        };
        let mut foothold = self.rule.foothold(&input);
        let reach = foothold - input.stance_ankle;
        if reach.norm() > self.config.max_step_reach_m {
            foothold = input.stance_ankle + reach * (self.config.max_step_reach_m / reach.norm());
        }
        // Keep the swing foot on its own side of the stance foot: crossed or touching feet trip the robot.
        let mut reach_in_heading = heading_from_world * (foothold - input.stance_ankle);
        let outward = swing_side.sign() * reach_in_heading.y;
        if outward < self.config.min_step_width_m {
            reach_in_heading.y = swing_side.sign() * self.config.min_step_width_m;
            foothold = input.stance_ankle + Rotation2::new(self.heading) * reach_in_heading;
        }

        let ground_z = self.feet[stance].z;
        let phase = (self.step_elapsed / self.config.step_time_s).min(1.0);
        let mut feet = self.feet;
        let mut yaws = self.foot_yaw;
        feet[swing_side.index()] = self.swing.position(foothold, ground_z, phase);
        yaws[swing_side.index()] = self.swing.yaw(self.touchdown_yaw, phase);
        let pelvis = Vector3::new(
            state.base_pos().x,
            state.base_pos().y,
            ground_z + self.config.pelvis_height_m,
        );
        (feet, yaws, pelvis)
    }

    /// Writes one leg's joint command for `target`, with the pelvis at `pelvis` (world), level, turned by
    /// `pelvis_from_world` (its measured yaw); the hip yaw turns the foot to `target.foot_yaw` relative to the
    /// walking heading.
    ///
    /// Ankle positions are taken in the measured-yaw frame so each foot goes where it is planned in the world
    /// whatever the pelvis yaw error: in the heading frame, a pelvis 10° off the heading dragged the stance foot
    /// sideways on the ground (~3 cm per 0.2 m of ankle offset) and twisted it. The hip yaw alone turns the pelvis
    /// towards the heading.
    fn command_leg(
        &self,
        side: Side,
        target: &LegTarget,
        pelvis: &Vector3<f64>,
        pelvis_from_world: &Rotation3<f64>,
        state: &RobotState,
        out: &mut JointCommand,
    ) {
        let ankle_in_pelvis = pelvis_from_world * (target.ankle_in_world - pelvis);
        let hip_yaw = wrap_angle(target.foot_yaw - self.heading)
            .clamp(-self.config.max_hip_yaw_rad, self.config.max_hip_yaw_rad);
        let angles = self
            .config
            .leg
            .inverse(side, &ankle_in_pelvis, hip_yaw)
            .as_array();
        let leg = &self.legs[side.index()];
        let jacobian = &state.feet[side.index()].jacobian;
        for (k, &j) in leg.index.iter().enumerate() {
            let [lo, hi] = leg.range[k];
            out.q_target[j] = angles[k].clamp(lo, hi);
            out.dq_target[j] = 0.0;
            if k == HIP_ROLL {
                out.kp[j] = self.config.hip_roll_kp;
                out.kd[j] = self.config.hip_roll_kd;
            } else {
                out.kp[j] = self.config.leg_kp;
                out.kd[j] = self.config.leg_kd;
            }
            let mut tau = 0.0;
            if self.config.gravity_feedforward {
                tau += state.bias_torque[j];
            }
            if self.config.contact_feedforward && target.support_share > 0.0 {
                // −Jᵀ f with f = (0, 0, share · M g) at the ankle: the ground pushes the foot up ...
                let load = self.weight * target.support_share;
                tau -= jacobian[(2, j)] * load;
                // ... and −(axis · r × f) with f acting `load_ahead` in front of the ankle instead: for a level foot
                // every pitch joint (hip pitch, knee, ankle) gets +load_ahead · load, whatever the foot's yaw.
                if PITCH_JOINTS.contains(&k) {
                    tau += target.load_ahead * load;
                }
            }
            out.tau_ff[j] = tau;
        }
    }
}

impl Locomotion for H1Dcm {
    fn name(&self) -> &'static str {
        "h1-dcm"
    }

    /// The double-support settle, then two steps so stepping is established before the first action.
    fn settle_s(&self) -> f64 {
        self.config.settle_time_s + 2.0 * self.config.step_time_s
    }

    fn reset(&mut self, state: &RobotState) {
        self.ramp.reset();
        self.drift = Vector2::zeros();
        self.heading = state.base_yaw();
        for side in Side::BOTH {
            self.feet[side.index()] = state.feet[side.index()].pos_in_world;
            self.foot_yaw[side.index()] = self.heading;
        }
        let ankle_z = self.feet[0].z.min(self.feet[1].z);
        let start_height = state.base_pos().z - ankle_z;
        // ω from the COM height above the ground once the pelvis has settled to its walking height.
        let com_height = state.com_in_world.z - (ankle_z - self.config.ankle_height_m)
            + (self.config.pelvis_height_m - start_height);
        self.rule.lipm = Lipm::new(com_height.max(0.3), self.gravity);
        // Bring the COM to rest where the first step (right stance) is a step in place: the DCM must reach the
        // left foot's periodic DCM position at touchdown, so it starts at cop_R + (ξ_touchdown − cop_R)/e^{ωT}.
        let first_stance = Side::Right;
        let first_swing = first_stance.other();
        let world_from_heading = Rotation2::new(self.heading);
        let stance_cop = self
            .rule
            .cop_reference(self.feet[first_stance.index()].xy(), self.heading);
        let swing_cop = self
            .rule
            .cop_reference(self.feet[first_swing.index()].xy(), self.heading);
        let swing_offset = self.rule.lipm.periodic_offset(
            Vector2::zeros(),
            self.config.step_time_s,
            self.config.step_width_m,
            first_swing.sign(),
        );
        let dcm_at_touchdown = swing_cop + world_from_heading * swing_offset;
        let growth = (self.rule.lipm.omega() * self.config.step_time_s).exp();
        let dcm_start = stance_cop + (dcm_at_touchdown - stance_cop) / growth;
        // Only the lateral part: moving the COM backwards needs the CoP ahead of it first, which the 40 N·m ankles
        // cannot give; a COM ahead of the stance CoP just makes the first step a forward one.
        let heading_from_world = Rotation2::new(-self.heading);
        let shift_in_heading = heading_from_world * (dcm_start - state.com_in_world.xy());
        let com_target =
            state.com_in_world.xy() + world_from_heading * Vector2::new(0.0, shift_in_heading.y);
        self.phase = Phase::Settling {
            elapsed: 0.0,
            pelvis_start: state.base_pos().xy(),
            pelvis_shift: com_target - state.com_in_world.xy(),
            start_height,
        };
        self.stance = first_stance;
        self.step_elapsed = 0.0;
        self.steps = 0;
        self.initialised = true;
    }

    fn update(
        &mut self,
        state: &RobotState,
        command: VelocityCommand,
        dt: f64,
        out: &mut JointCommand,
    ) {
        if !self.initialised {
            self.reset(state);
        }
        let (feet, yaws, pelvis, shares, load_ahead) = match self.phase {
            Phase::Settling {
                elapsed,
                pelvis_start,
                pelvis_shift,
                start_height,
            } => {
                let elapsed = elapsed + dt;
                let s = SwingTrajectory::blend(elapsed / self.config.settle_time_s);
                let ankle_z = self.feet[0].z.min(self.feet[1].z);
                let xy = pelvis_start + pelvis_shift * s;
                let height = start_height + (self.config.pelvis_height_m - start_height) * s;
                let pelvis = Vector3::new(xy.x, xy.y, ankle_z + height);
                if elapsed + TIME_EPSILON >= self.config.settle_time_s {
                    self.start_stepping();
                } else {
                    self.phase = Phase::Settling {
                        elapsed,
                        pelvis_start,
                        pelvis_shift,
                        start_height,
                    };
                }
                let ahead = self.com_ahead_of_feet(state);
                (
                    self.feet,
                    self.foot_yaw,
                    pelvis,
                    self.double_support_shares(state),
                    ahead,
                )
            }
            Phase::Stepping => {
                let command = self.ramp.step(command, dt);
                let (feet, yaws, pelvis) = self.plan_step(state, command, dt);
                let mut shares = [0.0; 2];
                shares[self.stance.index()] = 1.0;
                (
                    feet,
                    yaws,
                    pelvis,
                    shares,
                    [self.config.stance_load_ahead_m; 2],
                )
            }
        };
        let pelvis_from_world = Rotation3::from_axis_angle(&Vector3::z_axis(), -state.base_yaw());
        for side in Side::BOTH {
            let i = side.index();
            let target = LegTarget {
                ankle_in_world: feet[i],
                foot_yaw: yaws[i],
                support_share: shares[i],
                load_ahead: load_ahead[i],
            };
            self.command_leg(side, &target, &pelvis, &pelvis_from_world, state, out);
        }
        for &(j, joint) in &self.upper_body {
            out.q_target[j] = joint.q;
            out.dq_target[j] = 0.0;
            out.kp[j] = joint.kp;
            out.kd[j] = joint.kd;
            out.tau_ff[j] = if self.config.gravity_feedforward {
                state.bias_torque[j]
            } else {
                0.0
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The leg targets the controller commands in stance and swing (ankle below the hip, ahead of it, lifted, with
    /// hip yaw) are reached: forward kinematics of the IK's angles returns the target, for both legs.
    #[test]
    fn leg_targets_round_trip_through_the_ik_and_back() {
        let geometry = LegGeometry::default();
        for side in Side::BOTH {
            let y = if side == Side::Left { 0.11 } else { -0.11 };
            for (target, hip_yaw) in [
                (Vector3::new(0.02, y, -0.885), 0.1),
                (Vector3::new(0.12, y, -0.86), -0.2),
                (Vector3::new(-0.08, y, -0.80), 0.0),
            ] {
                let angles = geometry.inverse(side, &target, hip_yaw);
                let reached = geometry.forward(side, &angles);
                assert!(
                    (reached - target).norm() < 1e-9,
                    "{side:?}: {target:?} → {reached:?}"
                );
            }
        }
    }
}
