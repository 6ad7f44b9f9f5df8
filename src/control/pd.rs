//! The per-joint PD law the sim applies on every physics step, as a reference for tests and tools.

/// `τ = τ_ff + kp (q* − q) + kd (dq* − dq)`, clipped to `[lo, hi]` [N·m].
#[allow(clippy::too_many_arguments)]
pub fn pd_torque(
    q_target: f64,
    dq_target: f64,
    kp: f64,
    kd: f64,
    tau_ff: f64,
    q: f64,
    dq: f64,
    limit: [f64; 2],
) -> f64 {
    (tau_ff + kp * (q_target - q) + kd * (dq_target - dq)).clamp(limit[0], limit[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_at_target_and_clipped_to_limits() {
        assert_eq!(
            pd_torque(0.3, 0.0, 800.0, 20.0, 0.0, 0.3, 0.0, [-40.0, 40.0]),
            0.0
        );
        assert_eq!(
            pd_torque(0.3, 0.0, 800.0, 20.0, 0.0, 0.0, 0.0, [-40.0, 40.0]),
            40.0
        );
        assert_eq!(
            pd_torque(0.0, 1.0, 0.0, 2.0, -1.0, 0.0, 0.0, [-40.0, 40.0]),
            1.0
        );
    }
}
