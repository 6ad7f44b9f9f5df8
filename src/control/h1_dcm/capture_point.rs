//! Linear inverted pendulum (LIPM) capture-point maths and the DCM foothold rule.
//!
//! With COM height z and ω = √(g/z), the divergent component of motion (DCM, the instantaneous capture point) is
//! ξ = x + ẋ/ω. With the centre of pressure fixed at p it evolves as ξ̇ = ω(ξ − p), so
//! ξ(t + Δ) = p + (ξ(t) − p)·e^{ωΔ}.
//!
//! For a periodic gait of step time T, step vector L (= v·T) and step width W, the DCM at the start of every step
//! sits at the offset (b_x, b_y) from the stance centre of pressure, with b_x = L/(e^{ωT} − 1) and
//! b_y = ±W/(1 + e^{ωT}) (Englsberger 2015). The next foothold is the predicted DCM at touchdown minus that offset.

use nalgebra::{Rotation2, Vector2};

/// The linear inverted pendulum of a given natural frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lipm {
    omega: f64,
}

impl Lipm {
    /// Pendulum of COM height `com_height` [m] under gravity `gravity` [m/s²].
    pub fn new(com_height: f64, gravity: f64) -> Lipm {
        Lipm {
            omega: (gravity / com_height).sqrt(),
        }
    }

    /// Natural frequency ω [1/s].
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// DCM ξ = x + ẋ/ω [m].
    pub fn dcm(&self, com: Vector2<f64>, com_vel: Vector2<f64>) -> Vector2<f64> {
        com + com_vel / self.omega
    }

    /// DCM after `horizon` [s] with the centre of pressure held at `cop` [m].
    pub fn predict_dcm(&self, dcm: Vector2<f64>, cop: Vector2<f64>, horizon: f64) -> Vector2<f64> {
        cop + (dcm - cop) * (self.omega * horizon).exp()
    }

    /// Periodic offset b of the DCM from a foot's centre of pressure at the start of that foot's stance, in the
    /// heading frame [m]: `step` (velocity × step time) / (e^{ωT} − 1) along the walk, and W/(1 + e^{ωT})
    /// inwards, away from the foot's side (`foot_sign` +1 left, −1 right).
    pub fn periodic_offset(
        &self,
        step: Vector2<f64>,
        step_time_s: f64,
        step_width_m: f64,
        foot_sign: f64,
    ) -> Vector2<f64> {
        let growth = (self.omega * step_time_s).exp();
        step / (growth - 1.0) - Vector2::new(0.0, foot_sign * step_width_m / (1.0 + growth))
    }
}

/// The COM velocity that makes the pelvis move with the commanded twist: linear velocity `base_vel` of the
/// pelvis origin and yaw rate `yaw_rate` [rad/s], with the COM at `com_from_base` from the pelvis origin, all in the
/// heading frame [m/s, m]. The rule regulates the COM, which rides ~3 cm ahead of the pelvis origin; steered
/// with the command itself, a turning robot walked ±ω·3 cm/s sideways (lateral walking with a same-sign yaw rate
/// 31 % slow, the opposite sign 7–10 % fast, turning in place drifted 0.013 m/s sideways).
pub fn com_velocity_for_base_twist(
    base_vel: Vector2<f64>,
    yaw_rate: f64,
    com_from_base: Vector2<f64>,
) -> Vector2<f64> {
    // Rigid-body kinematics: v_com = v_base + ω ẑ × r.
    base_vel + Vector2::new(-yaw_rate * com_from_base.y, yaw_rate * com_from_base.x)
}

/// Gains of the foothold rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootholdRule {
    /// The pendulum.
    pub lipm: Lipm,
    /// Step time T [s].
    pub step_time_s: f64,
    /// Step width W [m].
    pub step_width_m: f64,
    /// Centre-of-pressure reference point ahead of the ankle, along the foot [m].
    pub cop_offset_m: f64,
    /// Raibert trim: foothold shift per unit velocity error along the heading [s].
    pub raibert_gain_s: f64,
    /// Raibert trim across the heading [s].
    pub lateral_raibert_gain_s: f64,
    /// Integral trim: foothold shift per metre of accumulated drift ∫(v − v*) dt [m/m].
    pub integral_gain: f64,
    /// Step vector fed forward for a commanded velocity v, as a fraction of v·T [1].
    pub step_length_scale: f64,
    /// … for a backward command [1].
    pub backward_step_length_scale: f64,
    /// … and across the heading [1].
    pub lateral_step_length_scale: f64,
}

/// What the foothold rule needs at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootholdInput {
    /// Stance ankle in the world, xy [m].
    pub stance_ankle: Vector2<f64>,
    /// Heading of the walking frame [rad].
    pub heading: f64,
    /// Measured DCM in the world [m].
    pub dcm: Vector2<f64>,
    /// Time left in this step [s].
    pub time_left: f64,
    /// Commanded velocity in the heading frame [m/s].
    pub vel_cmd: Vector2<f64>,
    /// Measured COM velocity in the heading frame [m/s].
    pub com_vel: Vector2<f64>,
    /// Accumulated drift ∫(v − v*) dt in the heading frame [m].
    pub drift: Vector2<f64>,
    /// +1 if the left foot swings, −1 if the right does.
    pub swing_sign: f64,
}

impl FootholdRule {
    /// The centre-of-pressure reference of an ankle at `ankle` [m] whose walking frame has yaw `heading` [rad].
    pub fn cop_reference(&self, ankle: Vector2<f64>, heading: f64) -> Vector2<f64> {
        ankle + Rotation2::new(heading) * Vector2::new(self.cop_offset_m, 0.0)
    }

    /// Step-length fraction for a sagittal command `vx` [m/s]: forward and backward walk at different speeds.
    fn sagittal_scale(&self, vx: f64) -> f64 {
        if vx < 0.0 {
            self.backward_step_length_scale
        } else {
            self.step_length_scale
        }
    }

    /// Target xy of the swing ankle at touchdown [m, world].
    pub fn foothold(&self, input: &FootholdInput) -> Vector2<f64> {
        let world_from_heading = Rotation2::new(input.heading);
        let cop = self.cop_reference(input.stance_ankle, input.heading);
        let dcm_at_touchdown = self.lipm.predict_dcm(input.dcm, cop, input.time_left);
        let offset = self.lipm.periodic_offset(
            Vector2::new(
                input.vel_cmd.x * (self.step_time_s * self.sagittal_scale(input.vel_cmd.x)),
                input.vel_cmd.y * (self.step_time_s * self.lateral_step_length_scale),
            ),
            self.step_time_s,
            self.step_width_m,
            input.swing_sign,
        );
        let velocity_error = input.com_vel - input.vel_cmd;
        let trim = Vector2::new(
            velocity_error.x * self.raibert_gain_s,
            velocity_error.y * self.lateral_raibert_gain_s,
        ) + input.drift * self.integral_gain;
        let cop_target = dcm_at_touchdown + world_from_heading * (trim - offset);
        cop_target - world_from_heading * Vector2::new(self.cop_offset_m, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn omega_is_sqrt_g_over_z() {
        assert_relative_eq!(Lipm::new(0.9, 9.81).omega(), (9.81f64 / 0.9).sqrt());
    }

    /// The LIPM with fixed CoP p has x(t) = p + A e^{ωt} + B e^{−ωt}; its DCM is p + 2A e^{ωt}.
    #[test]
    fn dcm_prediction_matches_closed_form_pendulum() {
        let lipm = Lipm::new(0.93, 9.81);
        let w = lipm.omega();
        let p = Vector2::new(0.1, -0.05);
        let a = Vector2::new(0.02, 0.03);
        let b = Vector2::new(-0.01, 0.04);
        let x = |t: f64| p + a * (w * t).exp() + b * (-w * t).exp();
        let v = |t: f64| a * (w * (w * t).exp()) - b * (w * (-w * t).exp());
        for &(t0, horizon) in &[(0.0, 0.4), (0.13, 0.27), (0.5, 0.05)] {
            let predicted = lipm.predict_dcm(lipm.dcm(x(t0), v(t0)), p, horizon);
            let actual = lipm.dcm(x(t0 + horizon), v(t0 + horizon));
            assert_relative_eq!(predicted, actual, epsilon = 1e-12);
            assert_relative_eq!(
                actual,
                p + a * (2.0 * (w * (t0 + horizon)).exp()),
                epsilon = 1e-12
            );
        }
    }

    /// Stepping with the rule on an ideal LIPM from the periodic start converges to steps of exactly v·T and
    /// alternating width W.
    #[test]
    fn foothold_rule_is_periodic_on_the_ideal_pendulum() {
        let rule = FootholdRule {
            lipm: Lipm::new(0.93, 9.81),
            step_time_s: 0.4,
            step_width_m: 0.22,
            cop_offset_m: 0.028,
            raibert_gain_s: 0.0,
            lateral_raibert_gain_s: 0.0,
            integral_gain: 0.0,
            step_length_scale: 1.0,
            backward_step_length_scale: 1.0,
            lateral_step_length_scale: 1.0,
        };
        let vel = Vector2::new(0.3, 0.0);
        let mut stance = Vector2::new(0.0, -0.11);
        let mut swing_sign = 1.0;
        // Start at the periodic DCM offset from the (right) stance CoP.
        let cop = rule.cop_reference(stance, 0.0);
        let mut dcm = cop + rule.lipm.periodic_offset(vel * 0.4, 0.4, 0.22, -swing_sign);
        for _ in 0..6 {
            let input = FootholdInput {
                stance_ankle: stance,
                heading: 0.0,
                dcm,
                time_left: 0.4,
                vel_cmd: vel,
                com_vel: vel,
                drift: Vector2::zeros(),
                swing_sign,
            };
            let next = rule.foothold(&input);
            assert_relative_eq!(next.x - stance.x, 0.3 * 0.4, epsilon = 1e-12);
            assert_relative_eq!(next.y - stance.y, swing_sign * 0.22, epsilon = 1e-12);
            dcm = rule
                .lipm
                .predict_dcm(dcm, rule.cop_reference(stance, 0.0), 0.4);
            stance = next;
            swing_sign = -swing_sign;
        }
    }

    #[test]
    fn raibert_trim_moves_the_foothold_with_the_velocity_error() {
        let rule = FootholdRule {
            lipm: Lipm::new(0.93, 9.81),
            step_time_s: 0.4,
            step_width_m: 0.22,
            cop_offset_m: 0.028,
            raibert_gain_s: 0.1,
            lateral_raibert_gain_s: 0.2,
            integral_gain: 0.3,
            step_length_scale: 1.0,
            backward_step_length_scale: 1.0,
            lateral_step_length_scale: 1.0,
        };
        let base = FootholdInput {
            stance_ankle: Vector2::new(0.0, 0.0),
            heading: std::f64::consts::FRAC_PI_2,
            dcm: Vector2::new(0.0, 0.05),
            time_left: 0.2,
            vel_cmd: Vector2::zeros(),
            com_vel: Vector2::zeros(),
            drift: Vector2::zeros(),
            swing_sign: 1.0,
        };
        let faster = FootholdInput {
            com_vel: Vector2::new(0.5, 0.0),
            ..base
        };
        let sideways = FootholdInput {
            com_vel: Vector2::new(0.0, 0.5),
            ..base
        };
        // Heading 90°: a forward velocity error in the heading frame moves the foot along world +y, a leftward
        // one along world −x, each by its own gain.
        assert_relative_eq!(
            rule.foothold(&faster) - rule.foothold(&base),
            Vector2::new(0.0, 0.05),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            rule.foothold(&sideways) - rule.foothold(&base),
            Vector2::new(-0.1, 0.0),
            epsilon = 1e-12
        );
    }

    /// A body turning at ω about a point: each point moves at ω × (its offset from that point).
    #[test]
    fn com_velocity_is_the_rigid_body_velocity_of_the_com_point() {
        // Turning in place (pelvis still), the COM 3 cm ahead moves left at 0.4 · 0.03 for a left turn.
        assert_relative_eq!(
            com_velocity_for_base_twist(Vector2::zeros(), 0.4, Vector2::new(0.03, 0.0)),
            Vector2::new(0.0, 0.012),
            epsilon = 1e-15
        );
        // A COM to the left of the pelvis moves backwards on a left turn; the pelvis's own velocity adds.
        assert_relative_eq!(
            com_velocity_for_base_twist(Vector2::new(0.1, -0.1), 0.5, Vector2::new(0.0, 0.02)),
            Vector2::new(0.09, -0.1),
            epsilon = 1e-15
        );
        // No yaw rate: the COM moves with the pelvis.
        let still =
            com_velocity_for_base_twist(Vector2::new(0.3, 0.1), 0.0, Vector2::new(0.05, 0.04));
        assert_relative_eq!(still, Vector2::new(0.3, 0.1), epsilon = 1e-15);
    }

    /// Backward commands take their own step fraction; forward and lateral ones keep theirs.
    #[test]
    fn backward_commands_use_the_backward_step_fraction() {
        let rule = |forward: f64, backward: f64| FootholdRule {
            lipm: Lipm::new(0.93, 9.81),
            step_time_s: 0.4,
            step_width_m: 0.22,
            cop_offset_m: 0.03,
            raibert_gain_s: 0.0,
            lateral_raibert_gain_s: 0.0,
            integral_gain: 0.0,
            step_length_scale: forward,
            backward_step_length_scale: backward,
            lateral_step_length_scale: 1.0,
        };
        let input = |vx: f64| FootholdInput {
            stance_ankle: Vector2::new(0.0, -0.11),
            heading: 0.0,
            dcm: Vector2::new(0.0, -0.05),
            time_left: 0.2,
            vel_cmd: Vector2::new(vx, 0.05),
            com_vel: Vector2::new(vx, 0.05),
            drift: Vector2::zeros(),
            swing_sign: 1.0,
        };
        let growth = (Lipm::new(0.93, 9.81).omega() * 0.4).exp();
        // The step vector's share of the foothold is −v·T·scale/(e^{ωT} − 1) (through the periodic offset).
        let backward = input(-0.2);
        let moved = rule(0.7, 0.85).foothold(&backward) - rule(0.7, 0.7).foothold(&backward);
        assert_relative_eq!(
            moved,
            Vector2::new(0.2 * 0.4 * 0.15 / (growth - 1.0), 0.0),
            epsilon = 1e-12
        );
        let forward = input(0.2);
        assert_relative_eq!(
            rule(0.7, 0.85).foothold(&forward),
            rule(0.7, 0.7).foothold(&forward),
            epsilon = 1e-15
        );
    }
}
