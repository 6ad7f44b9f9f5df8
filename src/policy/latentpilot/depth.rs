//! Depth as the model reads it: one byte per pixel in 4 cm steps, so that recorded training frames and live frames
//! reach the network through the same rounding.

/// Metres per depth code.
pub const DEPTH_STEP_M: f32 = 0.04;

/// The code of a depth of `depth_m` metres: 0..=255 in [`DEPTH_STEP_M`] steps, 10.2 m and beyond (and a value
/// that is not a number) read as 255, the farthest.
pub fn depth_code(depth_m: f32) -> u8 {
    if depth_m.is_finite() {
        (depth_m / DEPTH_STEP_M).round().clamp(0.0, 255.0) as u8
    } else {
        u8::MAX
    }
}

/// [`depth_code`] of every pixel of a metric depth image.
pub fn depth_codes(depth_m: &[f32]) -> Vec<u8> {
    depth_m.iter().map(|&d| depth_code(d)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_codes_round_to_4_cm_and_saturate_far_and_invalid_depths() {
        assert_eq!(
            depth_codes(&[
                0.0,
                0.019,
                0.021,
                1.0,
                10.2,
                50.0,
                -1.0,
                f32::NAN,
                f32::INFINITY
            ]),
            vec![0, 0, 1, 25, 255, 255, 0, 255, 255]
        );
    }
}
