//! Small geometric helpers shared by every layer.

use std::f64::consts::{PI, TAU};

/// `angle` wrapped to (−π, π] [rad].
pub fn wrap_angle(angle: f64) -> f64 {
    let wrapped = (angle + PI).rem_euclid(TAU) - PI;
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_into_the_half_open_interval() {
        assert_eq!(wrap_angle(0.0), 0.0);
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(TAU + 0.1) - 0.1).abs() < 1e-12);
        assert!((wrap_angle(-TAU - 0.1) + 0.1).abs() < 1e-12);
        // From 179° to −179° is +2°, not −358°.
        let step = wrap_angle(f64::to_radians(-179.0) - f64::to_radians(179.0));
        assert!((step.to_degrees() - 2.0).abs() < 1e-9);
    }
}
