//! The gait clock: which legs stand and which swing, by time alone.

use super::leg::Leg;

/// Where a leg is in its gait cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactPhase {
    /// On the ground; `progress` runs from 0 at touchdown to 1 at lift-off.
    Stance {
        /// Fraction of the stance done, in [0, 1).
        progress: f64,
    },
    /// In the air; `progress` runs from 0 at lift-off to 1 at touchdown.
    Swing {
        /// Fraction of the swing done, in [0, 1).
        progress: f64,
    },
}

impl ContactPhase {
    /// Whether the leg is on the ground.
    pub fn is_stance(self) -> bool {
        matches!(self, ContactPhase::Stance { .. })
    }
}

/// A periodic gait: every leg runs the same cycle (stance first, then swing), shifted by its phase offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitClock {
    period_s: f64,
    duty: f64,
    /// Cycle offset of each leg, indexed by [`Leg::index`], in [0, 1).
    offsets: [f64; 4],
    elapsed_s: f64,
}

impl GaitClock {
    /// A trot: FR and RL together at offset 0, FL and RR together half a cycle later.
    ///
    /// `period_s` is the cycle time [s] and `duty` the fraction of it each leg stands; the caller
    /// ([`Go2TrotConfig::validate`](super::Go2TrotConfig::validate)) checks `period_s > 0` and `0 < duty < 1`.
    pub fn trot(period_s: f64, duty: f64) -> GaitClock {
        let mut offsets = [0.0; 4];
        offsets[Leg::FrontLeft.index()] = 0.5;
        offsets[Leg::RearRight.index()] = 0.5;
        GaitClock {
            period_s,
            duty,
            offsets,
            elapsed_s: 0.0,
        }
    }

    /// Back to the start of the cycle.
    pub fn reset(&mut self) {
        self.elapsed_s = 0.0;
    }

    /// Moves the clock on by `dt` [s].
    pub fn advance(&mut self, dt: f64) {
        self.elapsed_s += dt;
    }

    /// Time since the last reset [s].
    pub fn elapsed_s(&self) -> f64 {
        self.elapsed_s
    }

    /// Duration of one stance [s].
    pub fn stance_duration_s(&self) -> f64 {
        self.period_s * self.duty
    }

    /// Duration of one swing [s].
    pub fn swing_duration_s(&self) -> f64 {
        self.period_s * (1.0 - self.duty)
    }

    /// Position of `leg` in its cycle, in [0, 1): stance on [0, duty), swing on [duty, 1).
    pub fn cycle_fraction(&self, leg: Leg) -> f64 {
        let fraction = (self.elapsed_s / self.period_s + self.offsets[leg.index()]).rem_euclid(1.0);
        // rem_euclid can round up to exactly 1.0 for tiny negative inputs.
        if fraction >= 1.0 {
            0.0
        } else {
            fraction
        }
    }

    /// Stance or swing, and how far along, for `leg` now.
    pub fn phase(&self, leg: Leg) -> ContactPhase {
        let fraction = self.cycle_fraction(leg);
        if fraction < self.duty {
            ContactPhase::Stance {
                progress: fraction / self.duty,
            }
        } else {
            ContactPhase::Swing {
                progress: (fraction - self.duty) / (1.0 - self.duty),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn progress(phase: ContactPhase) -> f64 {
        match phase {
            ContactPhase::Stance { progress } | ContactPhase::Swing { progress } => progress,
        }
    }

    #[test]
    fn trot_pairs_diagonal_legs_and_alternates_the_pairs() {
        let mut clock = GaitClock::trot(0.3, 0.5);
        for _ in 0..1000 {
            let fr = clock.phase(Leg::FrontRight);
            assert_eq!(fr, clock.phase(Leg::RearLeft));
            assert_eq!(clock.phase(Leg::FrontLeft), clock.phase(Leg::RearRight));
            assert_ne!(fr.is_stance(), clock.phase(Leg::FrontLeft).is_stance());
            clock.advance(0.00137);
        }
    }

    #[test]
    fn phases_at_known_times() {
        let mut clock = GaitClock::trot(0.3, 0.5);
        assert_eq!(
            clock.phase(Leg::FrontRight),
            ContactPhase::Stance { progress: 0.0 }
        );
        assert_eq!(
            clock.phase(Leg::FrontLeft),
            ContactPhase::Swing { progress: 0.0 }
        );
        clock.advance(0.075);
        let fr = clock.phase(Leg::FrontRight);
        assert!(fr.is_stance());
        assert_relative_eq!(progress(fr), 0.5, epsilon = 1e-12);
        let fl = clock.phase(Leg::FrontLeft);
        assert!(!fl.is_stance());
        assert_relative_eq!(progress(fl), 0.5, epsilon = 1e-12);
        clock.advance(0.15);
        assert!(!clock.phase(Leg::RearLeft).is_stance());
        assert_relative_eq!(progress(clock.phase(Leg::RearLeft)), 0.5, epsilon = 1e-9);
        clock.reset();
        assert_eq!(clock.elapsed_s(), 0.0);
        assert!(clock.phase(Leg::RearLeft).is_stance());
    }

    #[test]
    fn duty_sets_the_stance_share_of_the_cycle() {
        let mut clock = GaitClock::trot(0.4, 0.6);
        assert_relative_eq!(clock.stance_duration_s(), 0.24, epsilon = 1e-12);
        assert_relative_eq!(clock.swing_duration_s(), 0.16, epsilon = 1e-12);
        let (mut stance, n) = (0, 4000);
        for _ in 0..n {
            stance += usize::from(clock.phase(Leg::RearRight).is_stance());
            clock.advance(0.4 / f64::from(n));
        }
        assert!(
            (stance as f64 / f64::from(n) - 0.6).abs() < 1e-3,
            "{stance}"
        );
    }

    #[test]
    fn cycle_fraction_stays_in_unit_interval() {
        let mut clock = GaitClock::trot(0.3, 0.5);
        for _ in 0..10_000 {
            for leg in Leg::ALL {
                let f = clock.cycle_fraction(leg);
                assert!((0.0..1.0).contains(&f), "{f}");
                assert!((0.0..1.0).contains(&progress(clock.phase(leg))));
            }
            clock.advance(0.002);
        }
    }
}
