//! Gains and limits of closed-loop execution: the ones every robot uses, and the stepping biped's extras.

use serde::{Deserialize, Serialize};

use crate::config_check::{require, ConfigError, Rule};

/// Gains and limits of closed-loop execution (`[closed_loop]` in `actions.toml`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClosedLoopConfig {
    /// Done when the position error is below this [m] (default 0.05).
    pub position_tolerance_m: f64,
    /// … and the heading error below this [deg] (default 2).
    pub yaw_tolerance_deg: f64,
    /// Forward speed per metre of error along the heading [1/s] (default 1.5).
    pub position_gain: f64,
    /// Lateral speed per metre of error across the heading [1/s] (default 0.5; low, because a trotting or stepping
    /// robot answers a lateral command slowly and a stiff loop makes it sway).
    pub lateral_gain: f64,
    /// Largest forward speed commanded [m/s] (default 0.5).
    pub max_speed_m_s: f64,
    /// Smallest forward speed commanded while outside the tolerance [m/s] (default 0.12).
    pub min_speed_m_s: f64,
    /// Largest lateral speed commanded [m/s] (default 0.1).
    pub max_lateral_m_s: f64,
    /// Largest change of the forward/lateral command [m/s²] (default 1.0): walking controllers fall on steps.
    pub max_accel_m_s2: f64,
    /// Largest change of the yaw-rate command [rad/s²] (default 2.0).
    pub max_yaw_accel_rad_s2: f64,
    /// Yaw rate per radian of heading error [1/s] (default 2.0).
    pub yaw_gain: f64,
    /// Largest yaw rate commanded [rad/s] (default 0.6).
    pub max_yaw_rate_rad_s: f64,
    /// Smallest yaw rate commanded while outside the tolerance [rad/s] (default 0.15).
    pub min_yaw_rate_rad_s: f64,
    /// The pose must stay within both tolerances this long before the action is done [s] (default 0.2); the P
    /// loop keeps closing the error meanwhile, so the action ends well inside the tolerance, not on its edge.
    pub settle_s: f64,
    /// An action that has not converged after this long ends as timed out [s] (default 8).
    pub timeout_s: f64,
    /// Compensations for a stepping biped (`[closed_loop.biped]`; default: all off).
    pub biped: BipedConfig,
}

impl Default for ClosedLoopConfig {
    fn default() -> Self {
        ClosedLoopConfig {
            position_tolerance_m: 0.05,
            yaw_tolerance_deg: 2.0,
            position_gain: 1.5,
            lateral_gain: 0.5,
            max_speed_m_s: 0.5,
            min_speed_m_s: 0.12,
            max_lateral_m_s: 0.1,
            max_accel_m_s2: 1.0,
            max_yaw_accel_rad_s2: 2.0,
            yaw_gain: 2.0,
            max_yaw_rate_rad_s: 0.6,
            min_yaw_rate_rad_s: 0.15,
            settle_s: 0.2,
            timeout_s: 8.0,
            biped: BipedConfig::default(),
        }
    }
}

impl ClosedLoopConfig {
    /// Checks that every gain, limit and duration is finite and in range (keys named from `closed_loop.`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (key, value) in [
            ("position_tolerance_m", self.position_tolerance_m),
            ("yaw_tolerance_deg", self.yaw_tolerance_deg),
            ("max_speed_m_s", self.max_speed_m_s),
            ("max_yaw_rate_rad_s", self.max_yaw_rate_rad_s),
            ("max_accel_m_s2", self.max_accel_m_s2),
            ("max_yaw_accel_rad_s2", self.max_yaw_accel_rad_s2),
            ("timeout_s", self.timeout_s),
        ] {
            require(&format!("closed_loop.{key}"), value, Rule::Positive)?;
        }
        for (key, value) in [
            ("position_gain", self.position_gain),
            ("lateral_gain", self.lateral_gain),
            ("max_lateral_m_s", self.max_lateral_m_s),
            ("min_speed_m_s", self.min_speed_m_s),
            ("yaw_gain", self.yaw_gain),
            ("min_yaw_rate_rad_s", self.min_yaw_rate_rad_s),
            ("settle_s", self.settle_s),
        ] {
            require(&format!("closed_loop.{key}"), value, Rule::NonNegative)?;
        }
        // A minimum speed is at most its maximum.
        require(
            "closed_loop.min_speed_m_s",
            self.min_speed_m_s,
            Rule::closed(0.0, self.max_speed_m_s),
        )?;
        require(
            "closed_loop.min_yaw_rate_rad_s",
            self.min_yaw_rate_rad_s,
            Rule::closed(0.0, self.max_yaw_rate_rad_s),
        )?;
        self.biped.validate()
    }
}

/// Closed-loop compensations for a stepping biped (the H1), whose velocity lags its command by ~0.5 s and whose
/// base sways ±4 cm per step (`[closed_loop.biped]`). Every default is off, which is what a trotting quadruped
/// needs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BipedConfig {
    /// Lateral gain used during FORWARD actions instead of `lateral_gain` [1/s] (default: unset, `lateral_gain`).
    /// A stepping robot that handles a lateral command badly while walking forward sets this to 0 and steers
    /// with `cross_track_yaw_gain`, while still closing lateral errors in place during TURN actions.
    pub forward_lateral_gain: Option<f64>,
    /// Extra heading toward the goal line per metre of cross-track error while driving forward [rad/m]
    /// (default 0.0; robots that answer lateral commands poorly, like the H1, steer with this instead). The extra
    /// heading is at most 0.26 rad (14.9°), just under one TURN.
    pub cross_track_yaw_gain: f64,
    /// Forward and lateral speed per metre of position error while holding position during TURN actions [1/s]
    /// (default: unset, `position_gain` forward and `lateral_gain` lateral). A robot whose velocity lags its
    /// command (~0.5 s for a stepping biped) oscillates back and forth around the goal under a stiff hold; a soft
    /// one still closes a small error within the turn's settle.
    pub turn_position_gain: Option<f64>,
    /// TURN only: done once the heading has been within `yaw_tolerance_deg` for `settle_s`, whatever the position
    /// error (default false: both tolerances). The position hold still acts while the robot turns; what is left
    /// of the error stays in the goal, which goals after it accumulate from, so the next FORWARD closes it. The
    /// H1's soft hold commands 0.6 × a 5–8 cm error, inside the stepper's dead band: the turn never met the
    /// position tolerance, timed out twice and the stuck rule fired with the robot standing in open space.
    pub turn_done_on_yaw: bool,
    /// FORWARD only: done, without settling and whatever the heading error, as soon as the along-track error
    /// (goal minus position along the measured heading) is below `position_tolerance_m`, including a goal already
    /// passed (default false). Consecutive FORWARD actions then make one continuous walk instead of a stop (down
    /// to `min_speed_m_s`), a settle and a restart every 0.25 m; cross-track and heading errors are still closed
    /// while walking, and an overshoot is closed by the next action.
    pub pass_through_forward: bool,
    /// With `pass_through_forward`: FORWARD is done once the along-track error minus this lead times the current
    /// forward command is below `position_tolerance_m` [s] (default 0.0: off). A robot whose velocity lags its
    /// command (~0.5 s for the stepping H1) coasts that far past the goal after the action ends; if a TURN follows,
    /// its position hold must then walk back against the coasting motion while turning, and the H1 swayed into roll
    /// falls. With the lead the robot coasts into the goal instead; a following FORWARD is unaffected (its goal is
    /// still 0.25 m further on, goals accumulate from the previous goal).
    pub pass_through_lead_s: f64,
    /// Window of the [`StrideFilter`](super::StrideFilter) on the measured position [s] (default 0.0: off, the raw
    /// base position is used). Set it to the stride (two steps): the P law and the done checks then see the pose
    /// with the per-step sway cancelled, instead of chasing it (alternating forward/backward and lateral
    /// commands) and meeting the 5 cm tolerance only by chance. The reported `ActionOutcome` errors always use
    /// the raw pose.
    pub stride_filter_s: f64,
}

impl BipedConfig {
    /// Checks that every gain and duration is finite and ≥ 0 (keys named from `closed_loop.biped.`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (key, gain) in [
            ("forward_lateral_gain", self.forward_lateral_gain),
            ("turn_position_gain", self.turn_position_gain),
        ] {
            if let Some(gain) = gain {
                require(&format!("closed_loop.biped.{key}"), gain, Rule::NonNegative)?;
            }
        }
        for (key, value) in [
            ("cross_track_yaw_gain", self.cross_track_yaw_gain),
            ("pass_through_lead_s", self.pass_through_lead_s),
            ("stride_filter_s", self.stride_filter_s),
        ] {
            require(
                &format!("closed_loop.biped.{key}"),
                value,
                Rule::NonNegative,
            )?;
        }
        Ok(())
    }
}
