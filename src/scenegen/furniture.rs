//! Landmarks (furniture) per room type, optional low obstacles, and suggested spawn points.
//!
//! Rules every placement obeys (checked for each candidate, a candidate that breaks one is dropped):
//!
//! 1. the footprint lies inside the room's walkable floor ([`super::layout::PlannedRoom::interior`]);
//! 2. it keeps [`ITEM_GAP_M`] from every other item of the room;
//! 3. it does not touch the clear zone of any doorway ([`PlannedDoor::clear_zone`], ≥ 1.2 m deep on both sides);
//! 4. it keeps [`SceneGenConfig::origin_clear_radius_m`] from the world origin (the robots' default spawn);
//! 5. the room's free space stays connected: on a 0.1 m grid, the cells farther than
//!    [`SceneGenConfig::robot_clearance_m`] from walls and items form one 4-connected component that contains
//!    every doorway's entry point (0.6 m in front of the opening) and the origin when it lies in the room.
//!
//! Wall items stand with their back [`WALL_GAP_M`] from a wall face; centre items (tables) only go into rooms whose
//! smaller side leaves ≥ 1 m around them. Items are boxes or vertical cylinders; a box's `yaw` (its front, local
//! +y, turned about z) is always a multiple of π/2, so the geom written to the MJCF is the axis-aligned footprint.

use super::layout::{Layout, PlannedDoor, Rect};
use super::{RoomType, SceneGenConfig};
use crate::rng::Rng;
use std::f64::consts::{FRAC_PI_2, PI};

/// Gap between a wall item's back and the wall face [m].
pub const WALL_GAP_M: f64 = 0.02;
/// Gap kept between two items [m].
pub const ITEM_GAP_M: f64 = 0.05;
/// Grid cell of the free-space connectivity check [m].
pub const GRID_CELL_M: f64 = 0.1;
/// Clearance of a suggested spawn point from walls, items and obstacles [m].
pub const SPAWN_CLEARANCE_M: f64 = 0.5;
/// Smallest distance between two spawn points of one room [m].
pub const SPAWN_SEPARATION_M: f64 = 1.0;
/// Depth in front of a doorway at which the connectivity check requires free space [m].
pub const DOOR_ENTRY_DEPTH_M: f64 = 0.6;

/// Primitive shape of an item.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// MuJoCo `box`.
    Box,
    /// MuJoCo `cylinder`, axis along z.
    Cylinder,
}

impl Shape {
    /// The MJCF / labels spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Shape::Box => "box",
            Shape::Cylinder => "cylinder",
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Placement {
    /// Back against a wall.
    Wall,
    /// Near the middle of the room.
    Center,
    /// Next to an already placed item of this category, facing it.
    Beside(&'static str),
}

/// One entry of the catalogue: `size` is width along the wall, depth, height [m].
#[derive(Clone, Copy, Debug)]
struct Item {
    category: &'static str,
    shape: Shape,
    size: [f64; 3],
    count: (u32, u32),
    placement: Placement,
}

const fn item(
    category: &'static str,
    shape: Shape,
    size: [f64; 3],
    count: (u32, u32),
    placement: Placement,
) -> Item {
    Item {
        category,
        shape,
        size,
        count,
        placement,
    }
}

use Placement::{Beside, Center, Wall};
use Shape::{Box as B, Cylinder as C};

/// Landmark categories per room type, in placement order (larger pieces first).
fn catalogue(kind: RoomType) -> &'static [Item] {
    const BEDROOM: &[Item] = &[
        item("bed", B, [1.6, 2.0, 0.55], (1, 1), Wall),
        item("wardrobe", B, [1.2, 0.6, 2.0], (1, 1), Wall),
        item("nightstand", B, [0.45, 0.4, 0.55], (1, 2), Wall),
    ];
    const KITCHEN: &[Item] = &[
        item("counter", B, [1.8, 0.6, 0.9], (1, 2), Wall),
        item("fridge", B, [0.75, 0.7, 1.8], (1, 1), Wall),
        item("kitchen_table", B, [1.2, 0.8, 0.75], (1, 1), Center),
    ];
    const LIVING: &[Item] = &[
        item("sofa", B, [2.0, 0.9, 0.8], (1, 1), Wall),
        item("tv_stand", B, [1.6, 0.45, 0.5], (1, 1), Wall),
        item("bookshelf", B, [1.0, 0.35, 1.8], (1, 1), Wall),
        item("armchair", B, [0.85, 0.85, 0.8], (1, 2), Wall),
        item("plant", C, [0.5, 0.5, 1.1], (0, 1), Wall),
    ];
    const BATHROOM: &[Item] = &[
        item("bathtub", B, [1.6, 0.75, 0.55], (1, 1), Wall),
        item("sink", B, [0.6, 0.45, 0.85], (1, 1), Wall),
        item("toilet", B, [0.4, 0.65, 0.4], (1, 1), Wall),
    ];
    const OFFICE: &[Item] = &[
        item("desk", B, [1.4, 0.7, 0.75], (1, 1), Wall),
        item("office_chair", C, [0.5, 0.5, 0.9], (1, 1), Beside("desk")),
        item("bookshelf", B, [1.0, 0.35, 1.8], (1, 2), Wall),
        item("cabinet", B, [0.8, 0.45, 0.9], (0, 1), Wall),
    ];
    const DINING: &[Item] = &[
        item("dining_table", B, [1.6, 0.9, 0.75], (1, 1), Center),
        item(
            "dining_chair",
            B,
            [0.45, 0.45, 0.9],
            (2, 4),
            Beside("dining_table"),
        ),
        item("cabinet", B, [1.2, 0.45, 0.9], (0, 1), Wall),
        item("plant", C, [0.45, 0.45, 1.0], (0, 1), Wall),
    ];
    const HALLWAY: &[Item] = &[
        item("cabinet", B, [0.8, 0.4, 0.9], (1, 1), Wall),
        item("plant", C, [0.45, 0.45, 1.0], (1, 2), Wall),
        item("coat_rack", C, [0.4, 0.4, 1.7], (0, 1), Wall),
    ];
    match kind {
        RoomType::Bedroom => BEDROOM,
        RoomType::Kitchen => KITCHEN,
        RoomType::LivingRoom => LIVING,
        RoomType::Bathroom => BATHROOM,
        RoomType::Office => OFFICE,
        RoomType::DiningRoom => DINING,
        RoomType::Hallway => HALLWAY,
    }
}

/// Every landmark category the generator can place, in a fixed order (used for MJCF materials).
pub fn categories() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for kind in RoomType::ALL {
        for it in catalogue(kind) {
            if !out.contains(&it.category) {
                out.push(it.category);
            }
        }
    }
    out
}

/// A placed item (landmark or low obstacle).
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedItem {
    /// Category (`"bed"`, …; `"obstacle"` for low obstacles).
    pub category: &'static str,
    /// Index of its room in [`Layout::rooms`].
    pub room: usize,
    /// Primitive.
    pub shape: Shape,
    /// Centre [m].
    pub center: [f64; 3],
    /// Half extents in the item's own frame (width, depth, height) [m]; a cylinder has (r, r, h/2).
    pub half: [f64; 3],
    /// Facing about z [rad]: a multiple of π/2.
    pub yaw: f64,
    /// World-frame footprint.
    pub footprint: Rect,
}

/// Everything placed inside the rooms.
#[derive(Clone, Debug, PartialEq)]
pub struct Furnishing {
    /// Landmarks, room by room in room order.
    pub landmarks: Vec<PlacedItem>,
    /// Low obstacles (empty unless enabled).
    pub obstacles: Vec<PlacedItem>,
    /// Suggested spawn points per room (same order as the rooms); the origin room's list starts with (0, 0).
    pub spawn_points: Vec<Vec<[f64; 2]>>,
}

/// Free-space grid of one room for the connectivity rule.
#[derive(Clone)]
struct FreeGrid {
    origin: [f64; 2],
    nx: usize,
    ny: usize,
    blocked: Vec<bool>,
}

impl FreeGrid {
    fn new(interior: &Rect, clearance: f64) -> FreeGrid {
        let nx = (interior.size(0) / GRID_CELL_M).floor().max(1.0) as usize;
        let ny = (interior.size(1) / GRID_CELL_M).floor().max(1.0) as usize;
        let origin = [
            interior.min[0] + (interior.size(0) - nx as f64 * GRID_CELL_M) / 2.0,
            interior.min[1] + (interior.size(1) - ny as f64 * GRID_CELL_M) / 2.0,
        ];
        let mut grid = FreeGrid {
            origin,
            nx,
            ny,
            blocked: vec![false; nx * ny],
        };
        for iy in 0..ny {
            for ix in 0..nx {
                let c = grid.cell_center(ix, iy);
                grid.blocked[iy * nx + ix] = interior.inner_clearance(c) < clearance;
            }
        }
        grid
    }

    fn cell_center(&self, ix: usize, iy: usize) -> [f64; 2] {
        [
            self.origin[0] + (ix as f64 + 0.5) * GRID_CELL_M,
            self.origin[1] + (iy as f64 + 0.5) * GRID_CELL_M,
        ]
    }

    fn cell_of(&self, p: [f64; 2]) -> Option<usize> {
        let fx = ((p[0] - self.origin[0]) / GRID_CELL_M).floor();
        let fy = ((p[1] - self.origin[1]) / GRID_CELL_M).floor();
        if fx < 0.0 || fy < 0.0 || fx >= self.nx as f64 || fy >= self.ny as f64 {
            return None;
        }
        Some(fy as usize * self.nx + fx as usize)
    }

    fn block(&mut self, r: &Rect, clearance: f64) {
        let lo_x = (((r.min[0] - clearance - self.origin[0]) / GRID_CELL_M)
            .floor()
            .max(0.0)) as usize;
        let lo_y = (((r.min[1] - clearance - self.origin[1]) / GRID_CELL_M)
            .floor()
            .max(0.0)) as usize;
        let hi_x = ((((r.max[0] + clearance - self.origin[0]) / GRID_CELL_M).ceil()).max(0.0)
            as usize)
            .min(self.nx);
        let hi_y = ((((r.max[1] + clearance - self.origin[1]) / GRID_CELL_M).ceil()).max(0.0)
            as usize)
            .min(self.ny);
        for iy in lo_y..hi_y {
            for ix in lo_x..hi_x {
                if r.distance_to(self.cell_center(ix, iy)) < clearance {
                    self.blocked[iy * self.nx + ix] = true;
                }
            }
        }
    }

    /// All free cells form one 4-connected component that contains every point of `must`.
    fn connected(&self, must: &[[f64; 2]]) -> bool {
        let mut must_cells = Vec::with_capacity(must.len());
        for &p in must {
            match self.cell_of(p) {
                Some(c) if !self.blocked[c] => must_cells.push(c),
                _ => return false,
            }
        }
        let total = self.blocked.iter().filter(|b| !**b).count();
        let start = match must_cells
            .first()
            .copied()
            .or_else(|| self.blocked.iter().position(|b| !*b))
        {
            Some(s) => s,
            None => return must.is_empty(),
        };
        let mut seen = vec![false; self.blocked.len()];
        let mut stack = vec![start];
        seen[start] = true;
        let mut reached = 0;
        while let Some(c) = stack.pop() {
            reached += 1;
            let (x, y) = (c % self.nx, c / self.nx);
            let mut push = |n: usize| {
                if !self.blocked[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            };
            if x > 0 {
                push(c - 1);
            }
            if x + 1 < self.nx {
                push(c + 1);
            }
            if y > 0 {
                push(c - self.nx);
            }
            if y + 1 < self.ny {
                push(c + self.nx);
            }
        }
        reached == total && must_cells.iter().all(|&c| seen[c])
    }
}

fn q(x: f64) -> f64 {
    super::layout::quantize(x, 0.001)
}

fn footprint(center: [f64; 2], half_xy: [f64; 2]) -> Rect {
    Rect {
        min: [center[0] - half_xy[0], center[1] - half_xy[1]],
        max: [center[0] + half_xy[0], center[1] + half_xy[1]],
    }
}

/// World half extents in xy of an item with own half extents `half` turned by `yaw` (a multiple of π/2).
fn world_half(half: [f64; 3], yaw: f64) -> [f64; 2] {
    if (yaw.abs() - FRAC_PI_2).abs() < 1e-6 {
        [half[1], half[0]]
    } else {
        [half[0], half[1]]
    }
}

struct RoomState {
    interior: Rect,
    zones: Vec<Rect>,
    must: Vec<[f64; 2]>,
    grid: FreeGrid,
    placed: Vec<Rect>,
}

impl RoomState {
    fn accepts(&self, fp: &Rect, cfg: &SceneGenConfig) -> Option<FreeGrid> {
        if !self.interior.contains_rect(fp) {
            return None;
        }
        if self
            .placed
            .iter()
            .any(|p| p.shrink(-ITEM_GAP_M).overlaps(fp))
        {
            return None;
        }
        if self.zones.iter().any(|z| z.overlaps(fp)) {
            return None;
        }
        if fp.distance_to([0.0, 0.0]) < cfg.origin_clear_radius_m {
            return None;
        }
        let mut grid = self.grid.clone();
        grid.block(fp, cfg.robot_clearance_m);
        grid.connected(&self.must).then_some(grid)
    }

    fn commit(&mut self, fp: Rect, grid: FreeGrid) {
        self.placed.push(fp);
        self.grid = grid;
    }
}

const CANDIDATES_PER_ITEM: usize = 40;

fn wall_candidate(rng: &mut Rng, interior: &Rect, size: [f64; 3]) -> ([f64; 2], f64) {
    let (w, d) = (size[0], size[1]);
    let side = rng.below(4);
    // side 0: south wall (front +y, yaw 0); 1: north (yaw π); 2: west (front +x, yaw −π/2); 3: east (yaw π/2).
    match side {
        0 | 1 => {
            let x = rng.range(interior.min[0] + w / 2.0, interior.max[0] - w / 2.0);
            let y = if side == 0 {
                interior.min[1] + WALL_GAP_M + d / 2.0
            } else {
                interior.max[1] - WALL_GAP_M - d / 2.0
            };
            ([x, y], if side == 0 { 0.0 } else { PI })
        }
        _ => {
            let y = rng.range(interior.min[1] + w / 2.0, interior.max[1] - w / 2.0);
            let x = if side == 2 {
                interior.min[0] + WALL_GAP_M + d / 2.0
            } else {
                interior.max[0] - WALL_GAP_M - d / 2.0
            };
            ([x, y], if side == 2 { -FRAC_PI_2 } else { FRAC_PI_2 })
        }
    }
}

fn beside_candidate(rng: &mut Rng, anchor: &Rect, size: [f64; 3]) -> ([f64; 2], f64) {
    let (w, d) = (size[0], size[1]);
    let gap = 0.1;
    let side = rng.below(4);
    // The item faces the anchor: on the anchor's south side it faces +y (yaw 0), and so on.
    match side {
        0 | 1 => {
            let x = rng.range(anchor.min[0] + w / 2.0, anchor.max[0] - w / 2.0);
            let y = if side == 0 {
                anchor.min[1] - gap - d / 2.0
            } else {
                anchor.max[1] + gap + d / 2.0
            };
            ([x, y], if side == 0 { 0.0 } else { PI })
        }
        _ => {
            let y = rng.range(anchor.min[1] + w / 2.0, anchor.max[1] - w / 2.0);
            let x = if side == 2 {
                anchor.min[0] - gap - d / 2.0
            } else {
                anchor.max[0] + gap + d / 2.0
            };
            ([x, y], if side == 2 { -FRAC_PI_2 } else { FRAC_PI_2 })
        }
    }
}

/// Places landmarks, optional low obstacles and spawn points into every room of `layout`.
pub fn furnish(layout: &Layout, rng: &mut Rng, cfg: &SceneGenConfig) -> Furnishing {
    let mut landmarks = Vec::new();
    let mut obstacles = Vec::new();
    let mut spawn_points = Vec::new();
    for (ri, room) in layout.rooms.iter().enumerate() {
        let interior = room.interior();
        let doors: Vec<&PlannedDoor> = layout.doors_of(ri).collect();
        let zones: Vec<Rect> = doors
            .iter()
            .map(|d| d.clear_zone(cfg.door_clear_depth_m))
            .collect();
        let mut must: Vec<[f64; 2]> = doors
            .iter()
            .map(|d| d.entry_point(room, DOOR_ENTRY_DEPTH_M))
            .collect();
        if interior.contains([0.0, 0.0]) {
            must.push([0.0, 0.0]);
        }
        let grid = FreeGrid::new(&interior, cfg.robot_clearance_m);
        let mut state = RoomState {
            interior,
            zones,
            must,
            grid,
            placed: Vec::new(),
        };
        let mut room_items: Vec<PlacedItem> = Vec::new();

        for it in catalogue(room.kind) {
            let count = rng.int_inclusive(it.count.0, it.count.1);
            for _ in 0..count {
                let half = match it.shape {
                    Shape::Box => [it.size[0] / 2.0, it.size[1] / 2.0, it.size[2] / 2.0],
                    Shape::Cylinder => [it.size[0] / 2.0, it.size[0] / 2.0, it.size[2] / 2.0],
                };
                let anchor = match it.placement {
                    Beside(cat) => match room_items.iter().find(|p| p.category == cat) {
                        Some(a) => Some(a.footprint),
                        None => break,
                    },
                    _ => None,
                };
                if let Center = it.placement {
                    let need = it.size[0].max(it.size[1]) + 2.0;
                    if state.interior.size(0).min(state.interior.size(1)) < need {
                        break;
                    }
                }
                for _ in 0..CANDIDATES_PER_ITEM {
                    let (xy, yaw) = match (it.placement, anchor) {
                        (Wall, _) => wall_candidate(rng, &state.interior, it.size),
                        (Beside(_), Some(a)) => beside_candidate(rng, &a, it.size),
                        _ => {
                            let c = state.interior.center();
                            let j = 0.15 * state.interior.size(0).min(state.interior.size(1));
                            let yaw = if rng.chance(0.5) { 0.0 } else { FRAC_PI_2 };
                            ([c[0] + rng.range(-j, j), c[1] + rng.range(-j, j)], yaw)
                        }
                    };
                    let xy = [q(xy[0]), q(xy[1])];
                    let fp = footprint(xy, world_half(half, yaw));
                    if let Some(grid) = state.accepts(&fp, cfg) {
                        state.commit(fp, grid);
                        room_items.push(PlacedItem {
                            category: it.category,
                            room: ri,
                            shape: it.shape,
                            center: [xy[0], xy[1], half[2]],
                            half,
                            yaw,
                            footprint: fp,
                        });
                        break;
                    }
                }
            }
        }

        if cfg.low_obstacles {
            for _ in 0..cfg.low_obstacles_per_room {
                for _ in 0..CANDIDATES_PER_ITEM {
                    let half = [
                        q(rng.range(0.15, 0.3)),
                        q(rng.range(0.15, 0.3)),
                        q(rng.range(0.05, 0.15) / 2.0),
                    ];
                    let i = state.interior;
                    let xy = [
                        q(rng.range(i.min[0] + half[0], i.max[0] - half[0])),
                        q(rng.range(i.min[1] + half[1], i.max[1] - half[1])),
                    ];
                    let fp = footprint(xy, [half[0], half[1]]);
                    if let Some(grid) = state.accepts(&fp, cfg) {
                        state.commit(fp, grid);
                        obstacles.push(PlacedItem {
                            category: "obstacle",
                            room: ri,
                            shape: Shape::Box,
                            center: [xy[0], xy[1], half[2]],
                            half,
                            yaw: 0.0,
                            footprint: fp,
                        });
                        break;
                    }
                }
            }
        }

        // Spawn points: the origin first (origin room), else the centre when free, then random free points.
        let mut points: Vec<[f64; 2]> = Vec::new();
        let free = |p: [f64; 2], points: &[[f64; 2]]| {
            state.interior.inner_clearance(p) >= SPAWN_CLEARANCE_M
                && state
                    .placed
                    .iter()
                    .all(|fp| fp.distance_to(p) >= SPAWN_CLEARANCE_M)
                && !state.zones.iter().any(|z| z.contains(p))
                && points.iter().all(|s| {
                    ((s[0] - p[0]).powi(2) + (s[1] - p[1]).powi(2)).sqrt() >= SPAWN_SEPARATION_M
                })
        };
        let first = if ri == layout.origin_room {
            [0.0, 0.0]
        } else {
            state.interior.center()
        };
        let first = [q(first[0]), q(first[1])];
        if free(first, &points) {
            points.push(first);
        }
        let mut tries = 0;
        while (points.len() as u32) < cfg.spawn_points_per_room && tries < 200 {
            tries += 1;
            let i = state.interior;
            let p = [
                q(rng.range(i.min[0], i.max[0])),
                q(rng.range(i.min[1], i.max[1])),
            ];
            if free(p, &points) {
                points.push(p);
            }
        }
        spawn_points.push(points);
        landmarks.extend(room_items);
    }
    Furnishing {
        landmarks,
        obstacles,
        spawn_points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> Rect {
        Rect {
            min: [0.0, 0.0],
            max: [4.0, 3.0],
        }
    }

    #[test]
    fn an_empty_room_is_connected() {
        let g = FreeGrid::new(&room(), 0.3);
        assert!(g.connected(&[[0.5, 0.5], [3.5, 2.5]]));
        assert!(
            !g.connected(&[[0.1, 0.1]]),
            "a point within the clearance of a wall is not free"
        );
    }

    #[test]
    fn a_wall_to_wall_item_splits_the_room() {
        let mut g = FreeGrid::new(&room(), 0.3);
        g.block(
            &Rect {
                min: [1.8, 0.0],
                max: [2.2, 2.5],
            },
            0.3,
        );
        assert!(
            !g.connected(&[[0.5, 1.5], [3.5, 1.5]]),
            "0.5 m gap is narrower than 2 × 0.3 m clearance"
        );
        let mut g = FreeGrid::new(&room(), 0.3);
        g.block(
            &Rect {
                min: [1.8, 0.0],
                max: [2.2, 1.5],
            },
            0.3,
        );
        assert!(g.connected(&[[0.5, 1.5], [3.5, 1.5]]));
    }

    #[test]
    fn every_category_has_a_colour_slot_and_unique_name() {
        let cats = categories();
        let mut sorted = cats.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), cats.len());
        assert!(cats.contains(&"bed") && cats.contains(&"toilet") && cats.contains(&"plant"));
    }
}
