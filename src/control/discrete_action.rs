//! VLN's discrete actions (R2R-CE codes) and how big each one is.

use serde::{Deserialize, Serialize};

/// A discrete navigation action, with VLN-CE's integer codes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum DiscreteAction {
    /// End the episode (code 0).
    Stop,
    /// Move forward by `ActionSizes::forward_m` (code 1).
    Forward,
    /// Turn counter-clockwise by `ActionSizes::turn_deg` (code 2).
    TurnLeft,
    /// Turn clockwise by `ActionSizes::turn_deg` (code 3).
    TurnRight,
}

/// Sizes of the discrete actions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActionSizes {
    /// FORWARD distance [m] (default 0.25, as R2R-CE and VLN-PE).
    pub forward_m: f64,
    /// TURN angle [deg] (default 15; RxR-CE uses 30).
    pub turn_deg: f64,
}

impl Default for ActionSizes {
    fn default() -> Self {
        ActionSizes {
            forward_m: 0.25,
            turn_deg: 15.0,
        }
    }
}

/// A token that is not an action.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("action #{index} `{token}` is not an action; use F (forward), L (turn left), R (turn right), S (stop) or codes 0–3")]
pub struct ParseActionError {
    /// Position in the list (1-based).
    pub index: usize,
    /// The offending token.
    pub token: String,
}

impl DiscreteAction {
    /// VLN-CE code (0 STOP, 1 FORWARD, 2 LEFT, 3 RIGHT).
    pub fn code(self) -> u8 {
        match self {
            DiscreteAction::Stop => 0,
            DiscreteAction::Forward => 1,
            DiscreteAction::TurnLeft => 2,
            DiscreteAction::TurnRight => 3,
        }
    }

    /// The action of a VLN-CE code.
    pub fn from_code(code: i64) -> Option<DiscreteAction> {
        match code {
            0 => Some(DiscreteAction::Stop),
            1 => Some(DiscreteAction::Forward),
            2 => Some(DiscreteAction::TurnLeft),
            3 => Some(DiscreteAction::TurnRight),
            _ => None,
        }
    }

    /// Parses a whitespace- or comma-separated list like `"F F L R S"` (also `forward`, `left`, codes `0`–`3`).
    pub fn parse_list(text: &str) -> Result<Vec<DiscreteAction>, ParseActionError> {
        text.split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .enumerate()
            .map(|(i, token)| {
                let action = match token.to_ascii_lowercase().as_str() {
                    "f" | "forward" | "1" => DiscreteAction::Forward,
                    "l" | "left" | "turn_left" | "2" => DiscreteAction::TurnLeft,
                    "r" | "right" | "turn_right" | "3" => DiscreteAction::TurnRight,
                    "s" | "stop" | "0" => DiscreteAction::Stop,
                    _ => {
                        return Err(ParseActionError {
                            index: i + 1,
                            token: token.to_string(),
                        })
                    }
                };
                Ok(action)
            })
            .collect()
    }

    /// (forward distance [m], turn [rad]) this action moves the goal pose by, in the robot's heading frame.
    pub fn displacement(self, sizes: &ActionSizes) -> (f64, f64) {
        let turn = sizes.turn_deg.to_radians();
        match self {
            DiscreteAction::Stop => (0.0, 0.0),
            DiscreteAction::Forward => (sizes.forward_m, 0.0),
            DiscreteAction::TurnLeft => (0.0, turn),
            DiscreteAction::TurnRight => (0.0, -turn),
        }
    }
}

impl std::fmt::Display for DiscreteAction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DiscreteAction::Stop => "STOP",
            DiscreteAction::Forward => "FORWARD",
            DiscreteAction::TurnLeft => "TURN_LEFT",
            DiscreteAction::TurnRight => "TURN_RIGHT",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_letters_words_and_codes() {
        let actions = DiscreteAction::parse_list("F f,forward L 3 s").expect("valid");
        use DiscreteAction::*;
        assert_eq!(
            actions,
            vec![Forward, Forward, Forward, TurnLeft, TurnRight, Stop]
        );
        for a in [Stop, Forward, TurnLeft, TurnRight] {
            assert_eq!(DiscreteAction::from_code(i64::from(a.code())), Some(a));
        }
    }

    #[test]
    fn bad_token_names_its_position() {
        let err = DiscreteAction::parse_list("F F X").unwrap_err();
        assert_eq!((err.index, err.token.as_str()), (3, "X"));
    }
}
