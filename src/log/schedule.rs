//! A rate on sim time: which ticks are due for a message logged at most every `interval`.

/// Fires at most once per interval of sim time [ns]; an interval of 0 never fires.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Every {
    interval_ns: u64,
    next_ns: u64,
}

impl Every {
    /// Every `interval_ns` nanoseconds of sim time.
    pub fn interval_ns(interval_ns: u64) -> Every {
        Every {
            interval_ns,
            next_ns: 0,
        }
    }

    /// At `rate` [Hz of sim time]; 0 or less never fires.
    pub fn hz(rate: f64) -> Every {
        Every::interval_ns(if rate > 0.0 {
            (1e9 / rate).round() as u64
        } else {
            0
        })
    }

    /// Ticks up to 1 % of the interval early still count, so a loop whose times are rounded down by a
    /// nanosecond still logs at the rate.
    fn late(&self, t_ns: u64) -> u64 {
        t_ns.saturating_add(self.interval_ns / 100)
    }

    /// Whether `t_ns` is due, without scheduling.
    pub fn would_be_due(&self, t_ns: u64) -> bool {
        self.interval_ns != 0 && self.late(t_ns) >= self.next_ns
    }

    /// Whether `t_ns` is due; a yes schedules the next.
    pub fn due(&mut self, t_ns: u64) -> bool {
        if !self.would_be_due(t_ns) {
            return false;
        }
        self.next_ns = (self.late(t_ns) / self.interval_ns)
            .saturating_add(1)
            .saturating_mul(self.interval_ns);
        true
    }

    /// Makes the next call due whatever its time.
    pub fn reset(&mut self) {
        self.next_ns = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_once_per_interval_and_zero_never() {
        let mut every = Every::hz(2.0);
        let fired: Vec<u64> = (0..=20)
            .map(|i| i * 100_000_000)
            .filter(|&t| every.due(t))
            .collect();
        assert_eq!(
            fired,
            vec![0, 500_000_000, 1_000_000_000, 1_500_000_000, 2_000_000_000]
        );
        let mut never = Every::hz(0.0);
        assert!(!(0..10).any(|i| never.due(i * 1_000_000_000)));
    }

    #[test]
    fn times_rounded_down_by_a_nanosecond_still_fire_at_the_rate() {
        let mut every = Every::hz(50.0);
        let due: Vec<bool> = (0..6u64)
            .map(|i| every.due((i * 10_000_000).saturating_sub(1)))
            .collect();
        assert_eq!(due, vec![true, false, true, false, true, false]);
    }
}
