//! PilotCache: the one Pilot Token a running policy carries from a decision to the next.

use candle_core::Tensor;

/// Holds z_{t−1}: the learned placeholder z_0 after [`PilotCache::reset`], then each decision's z_t.
#[derive(Clone, Debug)]
pub struct PilotCache {
    placeholder: Tensor,
    current: Tensor,
    writes: usize,
}

impl PilotCache {
    /// A cache that resets to `placeholder` ([1, d]).
    pub fn new(placeholder: Tensor) -> PilotCache {
        PilotCache {
            current: placeholder.clone(),
            placeholder,
            writes: 0,
        }
    }

    /// Back to z_0 (every new episode).
    pub fn reset(&mut self) {
        self.current = self.placeholder.clone();
        self.writes = 0;
    }

    /// What the next decision reads into the Pilot slot, [1, d].
    pub fn read(&self) -> &Tensor {
        &self.current
    }

    /// Overwrites the cache with this decision's z_t. Detached: inference keeps no graph.
    pub fn write(&mut self, pilot: &Tensor) {
        self.current = pilot.detach();
        self.writes += 1;
    }

    /// Decisions written since the last reset (0: the slot holds z_0).
    pub fn writes(&self) -> usize {
        self.writes
    }
}
