//! [`Go2Trot`]: the trot controller assembled from its parts, behind [`Locomotion`].

use nalgebra::{Rotation3, Vector2, Vector3};

use super::base_reference::BaseReference;
use super::config::Go2TrotConfig;
use super::error::Go2TrotError;
use super::foot_placement::RaibertPlacement;
use super::gait_clock::{ContactPhase, GaitClock};
use super::leg::Leg;
use super::leg_kinematics::LegGeometry;
use super::swing_trajectory::SwingTrajectory;
use crate::control::{Locomotion, VelocityCommand};
use crate::robot::{JointCommand, Robot, RobotState};

/// Where one leg's numbers live: its joints (hip, thigh, calf) in joint-map order and its foot in
/// `RobotState::feet`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct LegIndices {
    joints: [usize; 3],
    foot: usize,
}

/// What a leg is doing, with the world point it remembers.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LegMode {
    /// Not yet observed since the last reset.
    Unknown,
    /// Standing on `anchor_in_world` since touchdown [m].
    Stance { anchor_in_world: Vector3<f64> },
    /// Swinging since it lifted off at `liftoff_in_world` [m].
    Swing { liftoff_in_world: Vector3<f64> },
}

/// The Go2 kinematic trot. Build it with [`Go2Trot::new`]; `update` neither allocates nor fails.
#[derive(Clone, Debug)]
pub struct Go2Trot {
    config: Go2TrotConfig,
    legs: [LegIndices; 4],
    /// Vertical force each stance leg's feed-forward supports [N].
    stance_force_n: f64,
    clock: GaitClock,
    placement: RaibertPlacement,
    swing: SwingTrajectory,
    base: BaseReference,
    modes: [LegMode; 4],
}

impl Go2Trot {
    /// Binds the controller to `robot`: joints by name (`FR_hip_joint`, …), feet by name (`FR`, … in
    /// `robot.toml`), weight from the compiled model. Call [`Locomotion::reset`] before the first update.
    pub fn new(config: Go2TrotConfig, robot: &Robot) -> Result<Go2Trot, Go2TrotError> {
        config.validate()?;
        let mut legs = [LegIndices {
            joints: [0; 3],
            foot: 0,
        }; 4];
        for leg in Leg::ALL {
            let [hip, thigh, calf] = leg.joint_names();
            let joints = [
                robot.joints.index(hip)?,
                robot.joints.index(thigh)?,
                robot.joints.index(calf)?,
            ];
            let foot = robot
                .config
                .feet
                .iter()
                .position(|foot| foot.name == leg.name())
                .ok_or(Go2TrotError::MissingFoot { leg: leg.name() })?;
            legs[leg.index()] = LegIndices { joints, foot };
        }
        let mass_kg = robot.model.total_mass;
        let gravity_z = robot.model.gravity[2];
        if !(mass_kg.is_finite() && mass_kg > 0.0 && gravity_z.is_finite() && gravity_z < 0.0) {
            return Err(Go2TrotError::BadWeight { mass_kg, gravity_z });
        }
        Ok(Go2Trot::from_parts(config, legs, mass_kg * -gravity_z))
    }

    fn from_parts(config: Go2TrotConfig, legs: [LegIndices; 4], weight_n: f64) -> Go2Trot {
        let clock = GaitClock::trot(config.gait.period_s, config.gait.duty);
        Go2Trot {
            legs,
            stance_force_n: config.gains.stance_weight_share * weight_n,
            placement: RaibertPlacement {
                stance_duration_s: clock.stance_duration_s(),
                velocity_gain_s: config.placement.velocity_gain_s,
            },
            swing: SwingTrajectory {
                apex_height_m: config.swing.apex_height_m,
                ground_height_m: config.swing.ground_height_m,
            },
            base: BaseReference::new(
                config.base.height_m,
                config.base.max_position_lead_m,
                config.base.max_yaw_lead_rad,
            ),
            clock,
            modes: [LegMode::Unknown; 4],
            config,
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &Go2TrotConfig {
        &self.config
    }

    /// The gait clock (which legs stand now).
    pub fn clock(&self) -> &GaitClock {
        &self.clock
    }

    /// The desired base pose of the last update.
    pub fn base_reference(&self) -> &BaseReference {
        &self.base
    }

    fn geometry(&self) -> &LegGeometry {
        &self.config.leg
    }

    /// This tick's foot target for `leg` in the world, updating the leg's mode on a phase change [m].
    fn foot_target_in_world(
        &mut self,
        leg: Leg,
        state: &RobotState,
        command: VelocityCommand,
        world_from_heading: &Rotation3<f64>,
        vel_in_heading: &Vector2<f64>,
    ) -> (Vector3<f64>, bool) {
        let measured = state.feet[self.legs[leg.index()].foot].pos_in_world;
        let mode = &mut self.modes[leg.index()];
        match self.clock.phase(leg) {
            ContactPhase::Stance { .. } => {
                let anchor = match *mode {
                    LegMode::Stance { anchor_in_world } => anchor_in_world,
                    LegMode::Unknown | LegMode::Swing { .. } => {
                        let anchor_in_world =
                            Vector3::new(measured.x, measured.y, self.swing.ground_height_m);
                        *mode = LegMode::Stance { anchor_in_world };
                        anchor_in_world
                    }
                };
                (anchor, true)
            }
            ContactPhase::Swing { progress } => {
                let liftoff = match *mode {
                    LegMode::Swing { liftoff_in_world } => liftoff_in_world,
                    LegMode::Unknown | LegMode::Stance { .. } => {
                        *mode = LegMode::Swing {
                            liftoff_in_world: measured,
                        };
                        measured
                    }
                };
                let nominal = self.config.leg.nominal_foot_in_base(leg, 0.0);
                let touchdown_from_base =
                    self.placement
                        .touchdown_in_heading(&nominal, vel_in_heading, command);
                // The base keeps moving at the commanded speed until touchdown.
                let remaining_s = (1.0 - progress) * self.clock.swing_duration_s();
                let base_travel = Vector3::new(command.vx, command.vy, 0.0) * remaining_s;
                let mut touchdown =
                    state.base_pos() + world_from_heading * (touchdown_from_base + base_travel);
                touchdown.z = self.swing.ground_height_m;
                (self.swing.position(&liftoff, &touchdown, progress), false)
            }
        }
    }
}

impl Locomotion for Go2Trot {
    fn name(&self) -> &'static str {
        "go2-trot"
    }

    fn reset(&mut self, state: &RobotState) {
        self.clock.reset();
        self.modes = [LegMode::Unknown; 4];
        let position = state.base_pos();
        self.base
            .reset(Vector2::new(position.x, position.y), state.base_yaw());
    }

    fn update(
        &mut self,
        state: &RobotState,
        command: VelocityCommand,
        dt: f64,
        out: &mut JointCommand,
    ) {
        let yaw = state.base_yaw();
        let world_from_heading = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let vel_in_heading = (world_from_heading.inverse() * state.base_vel_in_world).xy();
        let position = state.base_pos();
        self.base
            .update(Vector2::new(position.x, position.y), yaw, command, dt);
        let desired_position = self.base.position_in_world();
        let desired_from_world = self.base.world_from_desired_rotation().inverse();
        for leg in Leg::ALL {
            let (foot_in_world, stance) = self.foot_target_in_world(
                leg,
                state,
                command,
                &world_from_heading,
                &vel_in_heading,
            );
            let foot_in_hip = desired_from_world * (foot_in_world - desired_position)
                - self.geometry().hip_in_base(leg);
            let angles = self.geometry().inverse(leg.side(), &foot_in_hip).to_array();
            let indices = self.legs[leg.index()];
            let jacobian = &state.feet[indices.foot].jacobian;
            for (angle, joint) in angles.into_iter().zip(indices.joints) {
                out.q_target[joint] = angle;
                out.dq_target[joint] = 0.0;
                out.kp[joint] = self.config.gains.kp;
                out.kd[joint] = self.config.gains.kd;
                // τ = Jᵀ (0, 0, −f): only the z row of the foot Jacobian contributes.
                out.tau_ff[joint] = if stance {
                    -self.stance_force_n * jacobian[(2, joint)]
                } else {
                    0.0
                };
            }
        }
        self.clock.advance(dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::pd::pd_torque;
    use approx::assert_relative_eq;

    const WEIGHT_N: f64 = 15.2 * 9.81;

    /// A joint map that is not in leg order (the Go2 actuator order differs from qpos order), and feet in
    /// robot.toml order.
    fn shuffled_legs() -> [LegIndices; 4] {
        [
            LegIndices {
                joints: [3, 4, 5],
                foot: 0,
            },
            LegIndices {
                joints: [0, 1, 2],
                foot: 1,
            },
            LegIndices {
                joints: [9, 10, 11],
                foot: 2,
            },
            LegIndices {
                joints: [6, 7, 8],
                foot: 3,
            },
        ]
    }

    /// The robot standing at the desired height, feet on the ground under their hip-pitch joints.
    fn standing_state(config: &Go2TrotConfig, legs: &[LegIndices; 4]) -> RobotState {
        let mut state = RobotState::zeros(12, 4);
        state.world_from_base.translation.vector = Vector3::new(0.0, 0.0, config.base.height_m);
        for leg in Leg::ALL {
            let foot = &mut state.feet[legs[leg.index()].foot];
            foot.pos_in_world = config
                .leg
                .nominal_foot_in_base(leg, config.base.height_m - config.swing.ground_height_m)
                + Vector3::new(0.0, 0.0, config.base.height_m);
            for (k, joint) in legs[leg.index()].joints.into_iter().enumerate() {
                foot.jacobian[(2, joint)] = 0.1 * (k as f64 + 1.0);
            }
        }
        state
    }

    #[test]
    fn stance_targets_hold_a_standing_robot_and_swing_pd_is_zero_at_target() {
        let config = Go2TrotConfig::default();
        let legs = shuffled_legs();
        let mut controller = Go2Trot::from_parts(config, legs, WEIGHT_N);
        let state = standing_state(&config, &legs);
        controller.reset(&state);
        let mut out = JointCommand::zeros(12);
        controller.update(&state, VelocityCommand::ZERO, 0.002, &mut out);
        for leg in Leg::ALL {
            let indices = legs[leg.index()];
            let stance = leg == Leg::FrontRight || leg == Leg::RearLeft;
            let foot_in_hip = state.feet[indices.foot].pos_in_world
                - state.base_pos()
                - config.leg.hip_in_base(leg);
            let expected = config.leg.inverse(leg.side(), &foot_in_hip).to_array();
            for (k, joint) in indices.joints.into_iter().enumerate() {
                let (q, kp, kd, ff) = (
                    out.q_target[joint],
                    out.kp[joint],
                    out.kd[joint],
                    out.tau_ff[joint],
                );
                assert_eq!((kp, kd, out.dq_target[joint]), (100.0, 3.0, 0.0));
                // At q = q*, dq = 0 the PD part vanishes; only the stance feed-forward remains.
                let torque = pd_torque(q, 0.0, kp, kd, ff, q, 0.0, [-50.0, 50.0]);
                if stance {
                    assert_relative_eq!(q, expected[k], epsilon = 1e-12);
                    assert_relative_eq!(
                        torque,
                        -0.5 * WEIGHT_N * 0.1 * (k as f64 + 1.0),
                        epsilon = 1e-12
                    );
                } else {
                    assert_eq!(torque, 0.0, "{} joint {k}", leg.name());
                }
            }
        }
    }

    #[test]
    fn swing_feet_lift_and_stance_feet_stay_put() {
        let config = Go2TrotConfig::default();
        let legs = shuffled_legs();
        let mut controller = Go2Trot::from_parts(config, legs, WEIGHT_N);
        let state = standing_state(&config, &legs);
        controller.reset(&state);
        let mut out = JointCommand::zeros(12);
        // A quarter cycle on: the swing pair is at its apex.
        for _ in 0..38 {
            controller.update(&state, VelocityCommand::ZERO, 0.002, &mut out);
        }
        for leg in Leg::ALL {
            let indices = legs[leg.index()];
            let q = indices.joints.map(|j| out.q_target[j]);
            let angles = super::super::LegAngles {
                hip: q[0],
                thigh: q[1],
                calf: q[2],
            };
            let foot = controller.geometry().foot_in_base(leg, angles) + state.base_pos();
            let ground = config.swing.ground_height_m;
            if leg == Leg::FrontRight || leg == Leg::RearLeft {
                assert_relative_eq!(foot, state.feet[indices.foot].pos_in_world, epsilon = 1e-9);
            } else {
                assert!(
                    foot.z > ground + 0.9 * config.swing.apex_height_m,
                    "{}: {foot:?}",
                    leg.name()
                );
            }
        }
    }
}
