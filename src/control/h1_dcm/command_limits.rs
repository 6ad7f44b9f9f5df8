//! The velocity commands the H1 stepper is measured to walk for 20 s without a fall (`[command_limits]` in
//! `robots/h1/dcm.toml`; how closely each is tracked is in the README's "Robots and walking"). The controller does
//! not clamp to them: they document what was measured, and `tests/locomotion_h1.rs` walks their grid.

use serde::Deserialize;

use crate::config_check::{require_all, ConfigError, Rule};
use crate::control::VelocityCommand;

/// Measured command envelope of the stepper, each bound a magnitude ≥ 0 in the heading frame.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CommandLimits {
    /// Largest forward speed [m/s] (default 0.4).
    pub max_forward_m_s: f64,
    /// Largest backward speed [m/s] (default 0.2).
    pub max_backward_m_s: f64,
    /// Largest lateral speed, either side [m/s] (default 0.1).
    pub max_lateral_m_s: f64,
    /// Largest yaw rate, either way [rad/s] (default 0.4).
    pub max_yaw_rate_rad_s: f64,
}

impl Default for CommandLimits {
    fn default() -> Self {
        CommandLimits {
            max_forward_m_s: 0.4,
            max_backward_m_s: 0.2,
            max_lateral_m_s: 0.1,
            max_yaw_rate_rad_s: 0.4,
        }
    }
}

impl CommandLimits {
    /// Checks that every bound is finite and ≥ 0 (keys named from `command_limits.`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        require_all(
            &[
                ("command_limits.max_forward_m_s", self.max_forward_m_s),
                ("command_limits.max_backward_m_s", self.max_backward_m_s),
                ("command_limits.max_lateral_m_s", self.max_lateral_m_s),
                ("command_limits.max_yaw_rate_rad_s", self.max_yaw_rate_rad_s),
            ],
            Rule::NonNegative,
        )
    }

    /// Whether `command` lies inside the limits (bounds included).
    pub fn admit(&self, command: VelocityCommand) -> bool {
        (-self.max_backward_m_s..=self.max_forward_m_s).contains(&command.vx)
            && command.vy.abs() <= self.max_lateral_m_s
            && command.wz.abs() <= self.max_yaw_rate_rad_s
    }

    /// The grid of commands with each component at its lower bound, 0 or its upper bound (27 commands, the zero
    /// command among them): the corners, edge and face centres of the envelope.
    pub fn grid(&self) -> Vec<VelocityCommand> {
        let levels = |low: f64, high: f64| [-low, 0.0, high];
        let mut grid = Vec::with_capacity(27);
        for vx in levels(self.max_backward_m_s, self.max_forward_m_s) {
            for vy in levels(self.max_lateral_m_s, self.max_lateral_m_s) {
                for wz in levels(self.max_yaw_rate_rad_s, self.max_yaw_rate_rad_s) {
                    grid.push(VelocityCommand { vx, vy, wz });
                }
            }
        }
        grid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_spans_the_envelope_and_stays_inside_it() {
        let limits = CommandLimits::default();
        let grid = limits.grid();
        assert_eq!(grid.len(), 27);
        assert!(grid.iter().all(|&c| limits.admit(c)));
        assert!(grid.contains(&VelocityCommand::ZERO));
        assert!(grid.contains(&VelocityCommand {
            vx: -0.2,
            vy: 0.1,
            wz: -0.4
        }));
        assert!(!limits.admit(VelocityCommand {
            vx: -0.25,
            ..VelocityCommand::ZERO
        }));
        let mut bad = limits;
        bad.max_lateral_m_s = f64::NAN;
        assert!(bad.validate().is_err());
    }
}
