//! Small geometric helpers shared by every layer.

use std::f64::consts::{PI, TAU};

use nalgebra::Point2;

/// `angle` wrapped to (−π, π] [rad].
pub fn wrap_angle(angle: f64) -> f64 {
    let wrapped = (angle + PI).rem_euclid(TAU) - PI;
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

/// The median of `values` (the mean of the middle two for an even count), ordered by `f64::total_cmp` so a NaN
/// sorts last instead of panicking; `None` for no values.
pub fn median(values: &[f64]) -> Option<f64> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(sorted[n / 2]),
        _ => Some(0.5 * (sorted[n / 2 - 1] + sorted[n / 2])),
    }
}

/// The `q`-quantile of `values` (0 ≤ q ≤ 1) by the nearest-rank rule (the smallest value with at least q·n values
/// at or below it), ordered by `f64::total_cmp`; `None` for no values.
pub fn percentile(values: &[f64], q: f64) -> Option<f64> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let rank = (q.clamp(0.0, 1.0) * n as f64).ceil() as usize;
    Some(sorted[rank.clamp(1, n) - 1])
}

/// The point of the segment `a`–`b` closest to `point`, and its parameter along the segment (0 at `a`, 1 at `b`).
pub fn closest_on_segment(
    point: Point2<f64>,
    a: Point2<f64>,
    b: Point2<f64>,
) -> (f64, Point2<f64>) {
    let along = b - a;
    let length_sq = along.norm_squared();
    let t = if length_sq > 0.0 {
        ((point - a).dot(&along) / length_sq).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, a + along * t)
}

/// Distance from `point` to the segment `a`–`b` [m].
pub fn distance_to_segment(point: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    (point - closest_on_segment(point, a, b).1).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.95), Some(19.0));
        assert_eq!(percentile(&v, 0.5), Some(10.0));
        assert_eq!(percentile(&v, 1.0), Some(20.0));
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&[], 0.5), None);
    }

    #[test]
    fn median_of_odd_even_and_no_values() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[1.0, f64::NAN, 0.0]), Some(1.0));
    }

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

    #[test]
    fn the_closest_point_of_a_segment_is_clamped_to_its_ends() {
        let (a, b) = (Point2::new(0.0, 0.0), Point2::new(2.0, 0.0));
        assert_eq!(
            closest_on_segment(Point2::new(0.5, 1.0), a, b),
            (0.25, Point2::new(0.5, 0.0))
        );
        assert_eq!(closest_on_segment(Point2::new(-1.0, 1.0), a, b), (0.0, a));
        assert_eq!(closest_on_segment(Point2::new(3.0, -1.0), a, b), (1.0, b));
        assert_eq!(closest_on_segment(Point2::new(1.0, 1.0), a, a), (0.0, a));
        assert!(
            (distance_to_segment(Point2::new(3.0, 4.0), a, b) - 4.0f64.hypot(1.0)).abs() < 1e-12
        );
    }
}
