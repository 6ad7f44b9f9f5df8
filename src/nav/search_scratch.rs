//! Working memory of the planner's A*, kept between searches.
//!
//! An oracle plans once per decision and the metrics once per geodesic distance, on grids of 10⁴–10⁵ cells. Fresh
//! per-cell arrays for every search cost more than the search: allocating and zeroing them faulted in new pages
//! each time, about two thirds of the A* time in a `perf` profile of an H1 evaluation. A search here instead starts
//! a new *generation*: a cell's cost and parent count only when its stamp holds the current generation, so nothing
//! per cell is cleared between searches and the result is the same as with fresh arrays.

use std::collections::BinaryHeap;
use std::sync::Mutex;

/// Per-cell state of one A* search, valid only where the cell's stamp equals [`SearchScratch::generation`].
#[derive(Debug, Default)]
pub(crate) struct SearchScratch {
    /// Best known cost from the start [m], where `reached[cell] == generation`.
    g: Vec<f64>,
    /// Previous cell on the best known path, where `reached[cell] == generation`.
    parent: Vec<u32>,
    /// Generation in which the cell got a cost.
    reached: Vec<u32>,
    /// Generation in which the cell was expanded.
    closed: Vec<u32>,
    /// The current search's generation (never 0, the stamp of cells no search has touched).
    generation: u32,
    /// The open list, empty between searches (kept for its capacity).
    pub(crate) open: BinaryHeap<super::planner::Open>,
}

impl SearchScratch {
    /// Starts a search over `cells` cells: every cell unreached and open, the open list empty.
    pub(crate) fn begin(&mut self, cells: usize) {
        if self.g.len() != cells {
            self.g = vec![f64::INFINITY; cells];
            self.parent = vec![0; cells];
            self.reached = vec![0; cells];
            self.closed = vec![0; cells];
            self.generation = 0;
        }
        self.open.clear();
        self.generation = match self.generation.checked_add(1) {
            Some(next) => next,
            None => {
                // After 2³² − 1 searches the stamps would repeat: clear them once and start over.
                self.reached.fill(0);
                self.closed.fill(0);
                1
            }
        };
    }

    /// Best known cost of `cell` in this search [m] (infinite if unreached).
    pub(crate) fn cost(&self, cell: usize) -> f64 {
        if self.reached[cell] == self.generation {
            self.g[cell]
        } else {
            f64::INFINITY
        }
    }

    /// Records a better path to `cell`.
    pub(crate) fn reach(&mut self, cell: usize, cost: f64, parent: u32) {
        self.g[cell] = cost;
        self.parent[cell] = parent;
        self.reached[cell] = self.generation;
    }

    /// The previous cell of `cell` (reached in this search) on its best path.
    pub(crate) fn parent_of(&self, cell: usize) -> u32 {
        self.parent[cell]
    }

    /// Whether `cell` has been expanded in this search.
    pub(crate) fn is_closed(&self, cell: usize) -> bool {
        self.closed[cell] == self.generation
    }

    /// Marks `cell` expanded.
    pub(crate) fn close(&mut self, cell: usize) {
        self.closed[cell] = self.generation;
    }
}

/// Scratches for concurrent searches on one planner (workers share a scene's planner): a search takes one, or
/// makes one, and puts it back.
#[derive(Default)]
pub(crate) struct ScratchPool {
    idle: Mutex<Vec<SearchScratch>>,
}

impl ScratchPool {
    /// Runs `search` with a scratch from the pool.
    pub(crate) fn with<R>(&self, search: impl FnOnce(&mut SearchScratch) -> R) -> R {
        // A poisoned lock only means a search panicked while taking or returning a scratch; the vector itself is
        // intact, and a scratch is re-initialised by `begin` anyway.
        let taken = self
            .idle
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .pop();
        let mut scratch = taken.unwrap_or_default();
        let result = search(&mut scratch);
        self.idle
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .push(scratch);
        result
    }
}

/// A clone starts with no scratches: they are working memory, not state.
impl Clone for ScratchPool {
    fn clone(&self) -> ScratchPool {
        ScratchPool::default()
    }
}

impl std::fmt::Debug for ScratchPool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ScratchPool")
    }
}

/// Working memory never makes two planners differ.
impl PartialEq for ScratchPool {
    fn eq(&self, _other: &ScratchPool) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_generation_forgets_the_previous_search() {
        let mut scratch = SearchScratch::default();
        scratch.begin(4);
        scratch.reach(2, 1.5, 1);
        scratch.close(2);
        assert_eq!(scratch.cost(2), 1.5);
        assert!(scratch.is_closed(2));
        assert_eq!(scratch.parent_of(2), 1);
        scratch.begin(4);
        assert_eq!(scratch.cost(2), f64::INFINITY);
        assert!(!scratch.is_closed(2));
    }

    #[test]
    fn stamps_are_cleared_when_the_generation_wraps() {
        let mut scratch = SearchScratch::default();
        scratch.begin(3);
        scratch.generation = u32::MAX - 1;
        scratch.begin(3);
        scratch.reach(1, 2.0, 0);
        scratch.close(1);
        assert_eq!(scratch.generation, u32::MAX);
        // The next search wraps to generation 1: a cell stamped in generation 1 long ago must not count.
        scratch.reached[0] = 1;
        scratch.begin(3);
        assert_eq!(scratch.generation, 1);
        assert_eq!(scratch.cost(0), f64::INFINITY);
        assert_eq!(scratch.cost(1), f64::INFINITY);
        assert!(!scratch.is_closed(1));
    }

    #[test]
    fn a_grid_of_another_size_gets_fresh_arrays() {
        let mut scratch = SearchScratch::default();
        scratch.begin(2);
        scratch.reach(1, 1.0, 0);
        scratch.begin(5);
        assert_eq!(scratch.g.len(), 5);
        assert!((0..5).all(|cell| scratch.cost(cell) == f64::INFINITY));
    }

    #[test]
    fn the_pool_hands_a_returned_scratch_to_the_next_search() {
        let pool = ScratchPool::default();
        pool.with(|scratch| scratch.begin(7));
        let len = pool.with(|scratch| scratch.g.len());
        assert_eq!(len, 7);
    }
}
