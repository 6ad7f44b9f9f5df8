//! Shortest paths on an [`OccupancyGrid`]: A* on the 8-connected grid with octile costs and no corner cutting,
//! line-of-sight string pulling, geodesic distances, and the grid's [`GeodesicDistance`].
//!
//! Only free cells are traversable; the grid's outside is not. A start or goal outside the grid or in a blocked cell
//! is a [`PlanError`]; "no path" is `Ok(None)`.

use std::cmp::Ordering;

use nalgebra::{Point2, Point3};

use super::error::PlanError;
use super::occupancy::{CellState, OccupancyGrid};
use super::search_scratch::ScratchPool;
use crate::metrics::GeodesicDistance;

/// A path in the plane [m].
#[derive(Clone, Debug, PartialEq)]
pub struct NavPath {
    /// From the start to the goal. From [`GridPlanner::shortest_path`]: the start, the centres of the cells
    /// between, the goal; after [`GridPlanner::simplify`]: the corners only.
    pub waypoints: Vec<Point2<f64>>,
    /// Length of the polyline through `waypoints` [m].
    pub length_m: f64,
}

impl NavPath {
    fn new(waypoints: Vec<Point2<f64>>) -> NavPath {
        let length_m = waypoints.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        NavPath {
            waypoints,
            length_m,
        }
    }
}

/// A* planner over one grid. Also the grid's [`GeodesicDistance`]: start and goal in blocked cells are snapped to
/// the nearest free cell within `snap_radius_m`, anything else unanswerable is "unreachable" (`None`).
#[derive(Clone, Debug, PartialEq)]
pub struct GridPlanner {
    grid: OccupancyGrid,
    /// Per cell: connected-component label of free cells (4-connected, which is the A* connectivity: a diagonal
    /// step needs both orthogonal neighbours free), [`NO_COMPONENT`] for blocked cells.
    components: Vec<u32>,
    /// Per cell: free (traversable), the grid's cells as A* reads them.
    free: Vec<bool>,
    /// A* working memory, reused across searches (see [`super::search_scratch`]).
    scratch: ScratchPool,
    /// Radius within which [`GeodesicDistance::distance`] and [`PlanError`]'s `nearest_free` look for a free cell
    /// [m] (default: 0.5; a robot pressed against a wall has its centre ≈ its radius from it, inside the inflation).
    pub snap_radius_m: f64,
}

/// Open-list entry, ordered so that `BinaryHeap` pops the lowest f, then the lowest h (deepest first).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Open {
    f: f64,
    h: f64,
    index: u32,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Open) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then(other.h.total_cmp(&self.h))
            .then(other.index.cmp(&self.index))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Open) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

const NO_PARENT: u32 = u32::MAX;
const NO_COMPONENT: u32 = u32::MAX;

/// Labels the 4-connected components of free cells.
fn label_components(grid: &OccupancyGrid) -> Vec<u32> {
    let (w, h) = (grid.width, grid.height);
    let mut labels = vec![NO_COMPONENT; w * h];
    let mut stack = Vec::new();
    let mut next_label = 0;
    for seed in 0..w * h {
        if labels[seed] != NO_COMPONENT || grid.cells[seed] != CellState::Free {
            continue;
        }
        labels[seed] = next_label;
        stack.push(seed);
        while let Some(at) = stack.pop() {
            let (x, y) = (at % w, at / w);
            let neighbours = [
                (x > 0).then(|| at - 1),
                (x + 1 < w).then(|| at + 1),
                (y > 0).then(|| at - w),
                (y + 1 < h).then(|| at + w),
            ];
            for n in neighbours.into_iter().flatten() {
                if labels[n] == NO_COMPONENT && grid.cells[n] == CellState::Free {
                    labels[n] = next_label;
                    stack.push(n);
                }
            }
        }
        next_label += 1;
    }
    labels
}

impl GridPlanner {
    /// A planner over `grid` with the default snap radius.
    pub fn new(grid: OccupancyGrid) -> GridPlanner {
        GridPlanner {
            components: label_components(&grid),
            free: grid.cells.iter().map(|c| *c == CellState::Free).collect(),
            scratch: ScratchPool::default(),
            grid,
            snap_radius_m: 0.5,
        }
    }

    /// The grid.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    fn endpoint_cell(&self, xy: Point2<f64>, is_start: bool) -> Result<(usize, usize), PlanError> {
        let Some(cell) = self.grid.cell_of(xy) else {
            return Err(if is_start {
                PlanError::StartOutsideGrid { xy }
            } else {
                PlanError::GoalOutsideGrid { xy }
            });
        };
        if self.grid.is_free_cell(cell.0, cell.1) {
            return Ok(cell);
        }
        let nearest_free = self.grid.nearest_free(xy, self.snap_radius_m);
        Err(if is_start {
            PlanError::StartBlocked { xy, nearest_free }
        } else {
            PlanError::GoalBlocked { xy, nearest_free }
        })
    }

    /// Shortest 8-connected path from `from` to `to` (both in free cells): `Ok(None)` when none exists. Waypoints
    /// are `from`, the centres of the cells between, and `to`; diagonal steps never cut a blocked corner.
    pub fn shortest_path(
        &self,
        from: Point2<f64>,
        to: Point2<f64>,
    ) -> Result<Option<NavPath>, PlanError> {
        let start = self.endpoint_cell(from, true)?;
        let goal = self.endpoint_cell(to, false)?;
        let w = self.grid.width;
        if self.components[start.1 * w + start.0] != self.components[goal.1 * w + goal.0] {
            return Ok(None);
        }
        Ok(self.astar(start, goal).map(|cells| {
            let mut waypoints: Vec<Point2<f64>> = cells
                .iter()
                .map(|&(ix, iy)| self.grid.cell_center(ix, iy))
                .collect();
            if let Some(first) = waypoints.first_mut() {
                *first = from;
            }
            if waypoints.len() == 1 {
                waypoints.push(to);
            } else if let Some(last) = waypoints.last_mut() {
                *last = to;
            }
            NavPath::new(waypoints)
        }))
    }

    /// [`shortest_path`](Self::shortest_path), then [`simplify`](Self::simplify)d: the path an oracle follows.
    pub fn smooth_path(
        &self,
        from: Point2<f64>,
        to: Point2<f64>,
    ) -> Result<Option<NavPath>, PlanError> {
        if self.endpoint_cell(from, true).is_ok()
            && self.endpoint_cell(to, false).is_ok()
            && self.line_of_sight(from, to)
        {
            return Ok(Some(NavPath::new(vec![from, to])));
        }
        Ok(self
            .shortest_path(from, to)?
            .map(|path| self.simplify(&path)))
    }

    /// Geodesic distance: the length of [`smooth_path`](Self::smooth_path) [m] (on open ground, exactly the
    /// Euclidean distance). `Ok(None)`: unreachable.
    pub fn geodesic_distance(
        &self,
        from: Point2<f64>,
        to: Point2<f64>,
    ) -> Result<Option<f64>, PlanError> {
        Ok(self.smooth_path(from, to)?.map(|path| path.length_m))
    }

    /// String pulling: keeps a waypoint only where the straight line from the previous kept one to the next
    /// waypoint would leave the free cells. The result's segments all stay in free cells.
    pub fn simplify(&self, path: &NavPath) -> NavPath {
        let points = &path.waypoints;
        if points.len() <= 2 {
            return path.clone();
        }
        let mut kept = vec![points[0]];
        let mut anchor = 0;
        let mut i = anchor + 2;
        while i < points.len() {
            if self.line_of_sight(points[anchor], points[i]) {
                i += 1;
            } else {
                anchor = i - 1;
                kept.push(points[anchor]);
                i = anchor + 2;
            }
        }
        kept.push(points[points.len() - 1]);
        NavPath::new(kept)
    }

    /// Every cell the segment `a`–`b` passes through is free (where it passes exactly through a cell corner, both
    /// cells beside the corner must be free).
    pub fn line_of_sight(&self, a: Point2<f64>, b: Point2<f64>) -> bool {
        let grid = &self.grid;
        let (Some(mut cell), Some(end)) = (grid.cell_of(a), grid.cell_of(b)) else {
            return false;
        };
        if !grid.is_free_cell(cell.0, cell.1) {
            return false;
        }
        let res = grid.resolution_m;
        let d = b - a;
        let step_x: i64 = if d.x > 0.0 { 1 } else { -1 };
        let step_y: i64 = if d.y > 0.0 { 1 } else { -1 };
        let next_boundary = |origin: f64, index: usize, step: i64| {
            origin + (index as f64 + if step > 0 { 1.0 } else { 0.0 }) * res
        };
        let t_at = |boundary: f64, start: f64, delta: f64| {
            if delta.abs() < 1e-15 {
                f64::INFINITY
            } else {
                (boundary - start) / delta
            }
        };
        let mut t_max_x = t_at(next_boundary(grid.origin_xy.x, cell.0, step_x), a.x, d.x);
        let mut t_max_y = t_at(next_boundary(grid.origin_xy.y, cell.1, step_y), a.y, d.y);
        let t_delta_x = if d.x.abs() < 1e-15 {
            f64::INFINITY
        } else {
            res / d.x.abs()
        };
        let t_delta_y = if d.y.abs() < 1e-15 {
            f64::INFINITY
        } else {
            res / d.y.abs()
        };
        let moved = |c: (usize, usize), dx: i64, dy: i64| -> Option<(usize, usize)> {
            let x = c.0 as i64 + dx;
            let y = c.1 as i64 + dy;
            (x >= 0 && y >= 0).then_some((x as usize, y as usize))
        };
        let free = |c: Option<(usize, usize)>| c.is_some_and(|(x, y)| grid.is_free_cell(x, y));
        let max_steps = grid.width + grid.height + 4;
        for _ in 0..max_steps {
            if cell == end || t_max_x.min(t_max_y) > 1.0 {
                return true;
            }
            let tie = (t_max_x - t_max_y).abs() < 1e-9;
            if tie {
                // Through a corner: both side cells and the diagonal one.
                if !free(moved(cell, step_x, 0)) || !free(moved(cell, 0, step_y)) {
                    return false;
                }
                let Some(next) = moved(cell, step_x, step_y) else {
                    return false;
                };
                cell = next;
                t_max_x += t_delta_x;
                t_max_y += t_delta_y;
            } else if t_max_x < t_max_y {
                let Some(next) = moved(cell, step_x, 0) else {
                    return false;
                };
                cell = next;
                t_max_x += t_delta_x;
            } else {
                let Some(next) = moved(cell, 0, step_y) else {
                    return false;
                };
                cell = next;
                t_max_y += t_delta_y;
            }
            if !grid.is_free_cell(cell.0, cell.1) {
                return false;
            }
        }
        true
    }

    /// A* from `start` to `goal` (both free); the cells of the path, both ends included.
    fn astar(&self, start: (usize, usize), goal: (usize, usize)) -> Option<Vec<(usize, usize)>> {
        let grid = &self.grid;
        let (w, h) = (grid.width, grid.height);
        let res = grid.resolution_m;
        let diagonal = res * std::f64::consts::SQRT_2;
        let index = |x: usize, y: usize| (y * w + x) as u32;
        let heuristic = |x: usize, y: usize| {
            let dx = x.abs_diff(goal.0) as f64;
            let dy = y.abs_diff(goal.1) as f64;
            res * (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy))
        };
        let free = &self.free;
        let start_index = index(start.0, start.1);
        let goal_index = index(goal.0, goal.1);
        let wi = w as isize;
        // (dx, dy, flat offset); the first four are orthogonal.
        let steps: [(isize, isize, isize); 8] = [
            (1, 0, 1),
            (-1, 0, -1),
            (0, 1, wi),
            (0, -1, -wi),
            (1, 1, wi + 1),
            (1, -1, 1 - wi),
            (-1, 1, wi - 1),
            (-1, -1, -wi - 1),
        ];
        self.scratch.with(|search| {
            search.begin(w * h);
            search.reach(start_index as usize, 0.0, NO_PARENT);
            let h0 = heuristic(start.0, start.1);
            search.open.push(Open {
                f: h0,
                h: h0,
                index: start_index,
            });
            while let Some(Open { index: current, .. }) = search.open.pop() {
                let cur = current as usize;
                if search.is_closed(cur) {
                    continue;
                }
                search.close(cur);
                if current == goal_index {
                    let mut cells = vec![(cur % w, cur / w)];
                    let mut at = cur;
                    while at != start_index as usize {
                        at = search.parent_of(at) as usize;
                        cells.push((at % w, at / w));
                    }
                    cells.reverse();
                    search.open.clear();
                    return Some(cells);
                }
                let (cx, cy) = ((cur % w) as isize, (cur / w) as isize);
                let g_current = search.cost(cur);
                for (k, &(dx, dy, offset)) in steps.iter().enumerate() {
                    let (nx, ny) = (cx + dx, cy + dy);
                    if nx < 0 || ny < 0 || nx >= wi || ny >= h as isize {
                        continue;
                    }
                    let next = (cur as isize + offset) as usize;
                    if !free[next] || search.is_closed(next) {
                        continue;
                    }
                    let is_diagonal = k >= 4;
                    // No corner cutting: both orthogonal neighbours of a diagonal step must be free.
                    if is_diagonal
                        && !(free[(cur as isize + dx) as usize]
                            && free[(cur as isize + dy * wi) as usize])
                    {
                        continue;
                    }
                    let g_next = g_current + if is_diagonal { diagonal } else { res };
                    if g_next < search.cost(next) {
                        search.reach(next, g_next, current);
                        let h_next = heuristic(nx as usize, ny as usize);
                        search.open.push(Open {
                            f: g_next + h_next,
                            h: h_next,
                            index: next as u32,
                        });
                    }
                }
            }
            None
        })
    }
}

impl GeodesicDistance for GridPlanner {
    /// Geodesic distance in the plane (z ignored); start or goal in a blocked cell snap to the nearest free cell
    /// within `snap_radius_m` (the snap itself is added to the distance); outside the grid, or no free cell near,
    /// or no path: `None`.
    fn distance(&self, from: Point3<f64>, to: Point3<f64>) -> Option<f64> {
        let snap = |p: Point3<f64>| -> Option<(Point2<f64>, f64)> {
            let xy = Point2::new(p.x, p.y);
            if self.grid.is_free(xy) {
                return Some((xy, 0.0));
            }
            self.grid.cell_of(xy)?;
            let free = self.grid.nearest_free(xy, self.snap_radius_m)?;
            Some((free, (free - xy).norm()))
        };
        let (from_xy, from_snap) = snap(from)?;
        let (to_xy, to_snap) = snap(to)?;
        let d = self.geodesic_distance(from_xy, to_xy).ok()??;
        Some(d + from_snap + to_snap)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// 20 × 10 grid of 0.1 m cells at the origin with a wall x ∈ [1.0, 1.1), y ∈ [0, 0.8).
    fn walled() -> GridPlanner {
        let (w, h) = (20, 10);
        let mut cells = vec![CellState::Free; w * h];
        for iy in 0..8 {
            cells[iy * w + 10] = CellState::Occupied;
        }
        GridPlanner::new(OccupancyGrid {
            origin_xy: Point2::new(0.0, 0.0),
            resolution_m: 0.1,
            width: w,
            height: h,
            cells,
        })
    }

    /// A planner's searches reuse one scratch; each must find what a planner that never searched before finds,
    /// including after searches that ended without a path or at another goal.
    #[test]
    fn a_reused_search_finds_the_paths_of_a_fresh_planner() {
        let planner = walled();
        let mut queries = vec![];
        for i in 0..40 {
            let a = Point2::new(0.05 + 0.047 * i as f64, 0.05 + 0.023 * (i % 9) as f64);
            let b = Point2::new(1.95 - 0.031 * i as f64, 0.95 - 0.021 * (i % 7) as f64);
            queries.push((a, b));
        }
        // Unreachable and blocked endpoints in between leave a search stopped half way.
        queries.insert(5, (Point2::new(0.05, 0.05), Point2::new(1.05, 0.05)));
        queries.insert(20, (Point2::new(2.5, 0.05), Point2::new(0.05, 0.05)));
        for (a, b) in queries {
            let fresh = walled();
            assert_eq!(
                planner.shortest_path(a, b),
                fresh.shortest_path(a, b),
                "{a} -> {b}"
            );
            assert_eq!(
                planner.smooth_path(a, b),
                fresh.smooth_path(a, b),
                "{a} -> {b}"
            );
        }
    }

    #[test]
    fn open_line_is_euclidean_and_straight() {
        let planner = walled();
        let (a, b) = (Point2::new(0.05, 0.95), Point2::new(1.93, 0.91));
        assert!((planner.geodesic_distance(a, b).unwrap().unwrap() - (b - a).norm()).abs() < 1e-12);
        let raw = planner.shortest_path(a, b).unwrap().unwrap();
        assert_eq!(raw.waypoints.first(), Some(&a));
        assert_eq!(raw.waypoints.last(), Some(&b));
        assert_eq!(planner.simplify(&raw).waypoints, vec![a, b]);
    }

    #[test]
    fn detour_over_the_wall_top() {
        let planner = walled();
        let (a, b) = (Point2::new(0.55, 0.15), Point2::new(1.55, 0.15));
        assert!(!planner.line_of_sight(a, b));
        let raw = planner.shortest_path(a, b).unwrap().unwrap();
        assert!(raw.waypoints.iter().all(|p| planner.grid().is_free(*p)));
        let smooth = planner.simplify(&raw);
        assert!(smooth.waypoints.len() >= 3 && smooth.length_m <= raw.length_m + 1e-12);
        for w in smooth.waypoints.windows(2) {
            assert!(planner.line_of_sight(w[0], w[1]));
        }
        // Around the corner cell (1.0..1.1, 0.8..0.9): at least 2 · hypot(0.5, 0.65).
        let lower = 2.0 * 0.5f64.hypot(0.65);
        assert!(
            smooth.length_m > lower && smooth.length_m < lower + 0.3,
            "{}",
            smooth.length_m
        );
    }

    #[test]
    fn no_corner_cutting_and_errors() {
        let (w, h) = (3, 3);
        let mut cells = vec![CellState::Free; w * h];
        // Diagonal wall: (1,0) and (0,1) blocked; (0,0) can only leave diagonally between them.
        cells[1] = CellState::Occupied;
        cells[3] = CellState::Occupied;
        let planner = GridPlanner::new(OccupancyGrid {
            origin_xy: Point2::new(0.0, 0.0),
            resolution_m: 1.0,
            width: w,
            height: h,
            cells,
        });
        let corner = Point2::new(0.5, 0.5);
        assert_eq!(
            planner.shortest_path(corner, Point2::new(2.5, 2.5)),
            Ok(None)
        );
        assert!(!planner.line_of_sight(corner, Point2::new(1.5, 1.5)));
        assert!(matches!(
            planner.shortest_path(Point2::new(1.5, 0.5), corner),
            Err(PlanError::StartBlocked { .. })
        ));
        assert!(matches!(
            planner.geodesic_distance(corner, Point2::new(9.0, 0.0)),
            Err(PlanError::GoalOutsideGrid { .. })
        ));
        assert_eq!(
            planner.distance(Point3::new(0.5, 0.5, 0.0), Point3::new(2.5, 2.5, 0.0)),
            None
        );
        // Same cell.
        let p = Point2::new(2.2, 2.2);
        let same = planner
            .shortest_path(p, Point2::new(2.4, 2.2))
            .unwrap()
            .unwrap();
        assert_eq!(same.waypoints.len(), 2);
        assert!((same.length_m - 0.2).abs() < 1e-12);
    }

    #[test]
    fn trait_snaps_blocked_endpoints() {
        let planner = walled();
        // (1.05, 0.3) is inside the wall; nearest free centre is 0.95 or 1.15 → 0.1 away.
        let d = planner
            .distance(Point3::new(1.05, 0.35, 1.0), Point3::new(0.95, 0.35, 0.0))
            .unwrap();
        assert!((d - 0.1).abs() < 1e-9, "{d}");
        let far = GridPlanner {
            snap_radius_m: 0.01,
            ..walled()
        };
        assert_eq!(
            far.distance(Point3::new(1.05, 0.3, 0.0), Point3::new(0.5, 0.3, 0.0)),
            None
        );
    }
}
