//! A diverged simulation: the first generalised position or velocity that MuJoCo itself would call unstable (NaN,
//! ±∞, or larger in magnitude than its `mjMAXVAL`, 1e10).
//!
//! MuJoCo's own reaction to such a state (the "Nan, Inf or huge value in QACC" warning) is to reset the model to
//! `qpos0` at time 0 and go on, which would turn a blown-up episode into a silently teleported robot. The sim
//! disables that reset, so the bad values reach this side, and every state read is checked here: a diverged
//! episode ends as a typed error, never as a result.

use super::link::SimState;

/// MuJoCo's bound on a sane value (`mjMAXVAL` in `mjmodel.h`): beyond it `mj_checkPos`/`mj_checkVel` warn.
pub const MAX_VALUE: f64 = 1e10;

/// The first bad value of a state.
#[derive(Clone, Debug, PartialEq)]
pub struct BadValue {
    /// `qpos[3]`, `qvel[0]` or `time`.
    pub field: String,
    /// The value found.
    pub value: f64,
}

fn bad(value: f64) -> bool {
    !value.is_finite() || value.abs() > MAX_VALUE
}

/// The first bad value in the time, `qpos` or `qvel` of `state`, if any.
pub fn first_bad_value(state: &SimState) -> Option<BadValue> {
    if bad(state.header.time) {
        return Some(BadValue {
            field: "time".into(),
            value: state.header.time,
        });
    }
    for (name, values) in [("qpos", &state.qpos), ("qvel", &state.qvel)] {
        if let Some((i, &value)) = values.iter().enumerate().find(|(_, v)| bad(**v)) {
            return Some(BadValue {
                field: format!("{name}[{i}]"),
                value,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(qpos: Vec<f64>, qvel: Vec<f64>) -> SimState {
        SimState {
            qpos,
            qvel,
            ..SimState::default()
        }
    }

    #[test]
    fn nan_infinity_and_huge_values_are_bad_the_bound_itself_is_not() {
        assert_eq!(
            first_bad_value(&state(vec![0.0, MAX_VALUE, -MAX_VALUE], vec![1.0])),
            None
        );
        let found = first_bad_value(&state(vec![0.0, 1.0], vec![0.0, f64::NAN])).expect("NaN");
        assert_eq!(found.field, "qvel[1]");
        let found = first_bad_value(&state(vec![0.0, -2e10], vec![f64::INFINITY])).expect("huge");
        assert_eq!((found.field.as_str(), found.value), ("qpos[1]", -2e10));
        let mut s = state(vec![0.0], vec![0.0]);
        s.header.time = f64::NAN;
        assert_eq!(first_bad_value(&s).map(|b| b.field), Some("time".into()));
    }
}
