//! Why an episode ended: the per-tick safety [`Termination`] and the episode-level [`TerminationReason`].

use std::fmt;

use serde::{Deserialize, Serialize};

/// Which fall rule fired. The rules are checked in this order and the first that holds is reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallRule {
    /// |pitch| of the base exceeded `max_pitch_deg`.
    Pitch,
    /// |roll| of the base exceeded `max_roll_deg`.
    Roll,
    /// The base came closer to the lowest sole than `min_base_height_above_foot_m`.
    BaseHeight,
}

impl FallRule {
    /// `"pitch"`, `"roll"` or `"base_height"` (the serialized name).
    pub fn as_str(self) -> &'static str {
        match self {
            FallRule::Pitch => "pitch",
            FallRule::Roll => "roll",
            FallRule::BaseHeight => "base_height",
        }
    }
}

impl fmt::Display for FallRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A detected fall, with the values measured on the tick it was detected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FallEvent {
    /// Sim time of the tick [s].
    pub time_s: f64,
    /// Roll of the base (about x, ZYX Euler) [deg].
    pub roll_deg: f64,
    /// Pitch of the base (about y, ZYX Euler) [deg].
    pub pitch_deg: f64,
    /// Base z minus the lowest sole z [m]; `None` when the state has no feet (the height rule was not evaluated).
    pub base_height_above_foot_m: Option<f64>,
    /// The rule that fired (the first in [`FallRule`] order).
    pub rule: FallRule,
}

/// A detected stuck robot, with the values measured over the window that ended on the tick it was detected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StuckEvent {
    /// Sim time of the tick [s].
    pub time_s: f64,
    /// Commanded-motion time the window covered [s] (≥ the configured `window_s`, by less than one tick).
    pub window_s: f64,
    /// Horizontal (xy) distance between the base at the window start and now [m].
    pub displacement_m: f64,
    /// Net heading change over the window, unwrapped (sum of per-tick wrapped increments) [deg].
    pub turned_deg: f64,
}

/// What the per-tick [`SafetyMonitor`](super::SafetyMonitor) reports when it ends an episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Termination {
    /// The robot fell.
    Fall(FallEvent),
    /// The robot made no progress over a window of commanded motion.
    Stuck(StuckEvent),
    /// The robot state holds NaN or ±∞ (a diverged simulation). Neither rule can be evaluated on it, so the
    /// monitor stops the episode; it becomes [`TerminationReason::Error`], not a fall, so it does not inflate
    /// the fall rate.
    NonFiniteState {
        /// Sim time of the tick [s] (may itself be the non-finite value).
        time_s: f64,
        /// Which part of the state was not finite ("base pose", "foot position", "time").
        field: String,
    },
}

impl Termination {
    /// The episode-level label this termination becomes: `"fall"`, `"stuck"` or `"error"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Termination::Fall(_) => "fall",
            Termination::Stuck(_) => "stuck",
            Termination::NonFiniteState { .. } => "error",
        }
    }
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        TerminationReason::from(self.clone()).fmt(f)
    }
}

/// Why an episode ended, as recorded in reports.
///
/// Serialized adjacently tagged: `{"reason": "stop"}`, `{"reason": "fall", "detail": {…FallEvent…}}`,
/// `{"reason": "error", "detail": "message"}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", content = "detail", rename_all = "snake_case")]
pub enum TerminationReason {
    /// The policy called STOP.
    Stop,
    /// The episode reached its action (or physics-step) cap.
    MaxSteps,
    /// The robot fell.
    Fall(FallEvent),
    /// The robot was stuck.
    Stuck(StuckEvent),
    /// The episode could not go on (the sim died, the state diverged, the policy failed).
    Error(String),
}

impl TerminationReason {
    /// Exactly `"stop"`, `"max_steps"`, `"fall"`, `"stuck"` or `"error"` (the serialized tag).
    pub fn as_str(&self) -> &'static str {
        match self {
            TerminationReason::Stop => "stop",
            TerminationReason::MaxSteps => "max_steps",
            TerminationReason::Fall(_) => "fall",
            TerminationReason::Stuck(_) => "stuck",
            TerminationReason::Error(_) => "error",
        }
    }

    /// Whether the episode ended in a fall (counted by the fall rate).
    pub fn is_fall(&self) -> bool {
        matches!(self, TerminationReason::Fall(_))
    }

    /// Whether the episode ended stuck (counted by the stuck rate).
    pub fn is_stuck(&self) -> bool {
        matches!(self, TerminationReason::Stuck(_))
    }
}

impl From<Termination> for TerminationReason {
    fn from(termination: Termination) -> TerminationReason {
        match termination {
            Termination::Fall(event) => TerminationReason::Fall(event),
            Termination::Stuck(event) => TerminationReason::Stuck(event),
            Termination::NonFiniteState { time_s, field } => TerminationReason::Error(format!(
                "non-finite {field} in the robot state at t = {time_s} s"
            )),
        }
    }
}

impl fmt::Display for TerminationReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TerminationReason::Stop => f.write_str("stop"),
            TerminationReason::MaxSteps => f.write_str("max_steps"),
            TerminationReason::Fall(e) => {
                write!(
                    f,
                    "fall at t = {:.3} s ({} rule): roll {:.1}°, pitch {:.1}°, ",
                    e.time_s, e.rule, e.roll_deg, e.pitch_deg
                )?;
                match e.base_height_above_foot_m {
                    Some(h) => write!(f, "base {h:.3} m above the lowest sole"),
                    None => f.write_str("base height not measured (no feet)"),
                }
            }
            TerminationReason::Stuck(e) => write!(
                f,
                "stuck at t = {:.3} s: moved {:.3} m and turned {:.1}° in {:.2} s of commanded motion",
                e.time_s, e.displacement_m, e.turned_deg, e.window_s
            ),
            TerminationReason::Error(message) => write!(f, "error: {message}"),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn fall() -> FallEvent {
        FallEvent {
            time_s: 3.2,
            roll_deg: 20.0,
            pitch_deg: -1.24,
            base_height_above_foot_m: Some(0.8),
            rule: FallRule::Roll,
        }
    }

    fn stuck() -> StuckEvent {
        StuckEvent {
            time_s: 40.0,
            window_s: 12.5,
            displacement_m: 0.05,
            turned_deg: 3.0,
        }
    }

    #[test]
    fn as_str_is_exactly_the_report_labels() {
        assert_eq!(TerminationReason::Stop.as_str(), "stop");
        assert_eq!(TerminationReason::MaxSteps.as_str(), "max_steps");
        assert_eq!(TerminationReason::Fall(fall()).as_str(), "fall");
        assert_eq!(TerminationReason::Stuck(stuck()).as_str(), "stuck");
        assert_eq!(TerminationReason::Error("x".into()).as_str(), "error");
    }

    #[test]
    fn display_shows_the_measured_values() {
        let text = TerminationReason::Fall(fall()).to_string();
        assert_eq!(
            text,
            "fall at t = 3.200 s (roll rule): roll 20.0°, pitch -1.2°, base 0.800 m above the lowest sole"
        );
        let text = TerminationReason::Stuck(stuck()).to_string();
        assert_eq!(
            text,
            "stuck at t = 40.000 s: moved 0.050 m and turned 3.0° in 12.50 s of commanded motion"
        );
        assert_eq!(
            TerminationReason::Error("sim died".into()).to_string(),
            "error: sim died"
        );
        assert_eq!(TerminationReason::Stop.to_string(), "stop");
        assert_eq!(TerminationReason::MaxSteps.to_string(), "max_steps");
        let no_feet = FallEvent {
            base_height_above_foot_m: None,
            ..fall()
        };
        assert!(TerminationReason::Fall(no_feet)
            .to_string()
            .ends_with("base height not measured (no feet)"));
    }

    #[test]
    fn serialized_tag_matches_as_str_and_round_trips() {
        let reasons = [
            TerminationReason::Stop,
            TerminationReason::MaxSteps,
            TerminationReason::Fall(fall()),
            TerminationReason::Stuck(stuck()),
            TerminationReason::Error("boom".into()),
        ];
        for reason in reasons {
            let json = serde_json::to_value(&reason).unwrap();
            assert_eq!(json["reason"], reason.as_str());
            let back: TerminationReason = serde_json::from_value(json).unwrap();
            assert_eq!(back, reason);
        }
        let json = serde_json::to_value(TerminationReason::Fall(fall())).unwrap();
        assert_eq!(json["detail"]["rule"], "roll");
        assert_eq!(json["detail"]["base_height_above_foot_m"], 0.8);
    }

    #[test]
    fn non_finite_state_becomes_an_error_not_a_fall() {
        let t = Termination::NonFiniteState {
            time_s: 1.5,
            field: "base pose".into(),
        };
        assert_eq!(t.as_str(), "error");
        let reason = TerminationReason::from(t);
        assert!(!reason.is_fall());
        assert_eq!(reason.as_str(), "error");
        assert!(
            reason.to_string().contains("non-finite base pose"),
            "{reason}"
        );
    }

    #[test]
    fn termination_converts_to_the_same_reason() {
        assert_eq!(
            TerminationReason::from(Termination::Fall(fall())),
            TerminationReason::Fall(fall())
        );
        assert_eq!(
            TerminationReason::from(Termination::Stuck(stuck())),
            TerminationReason::Stuck(stuck())
        );
        assert_eq!(
            Termination::Fall(fall()).to_string(),
            TerminationReason::Fall(fall()).to_string()
        );
        assert!(TerminationReason::Fall(fall()).is_fall());
        assert!(TerminationReason::Stuck(stuck()).is_stuck());
        assert!(!TerminationReason::Stop.is_fall() && !TerminationReason::Stop.is_stuck());
    }
}
