//! The MJCF writer: world only (floor, lights, walls, thresholds, landmarks, obstacles, doorway marker sites and an
//! overhead camera), no robot and no `<option>`; robots are attached by `python_bridge/gaitgap_sim/scene.py`.
//!
//! Numbers are written with at most four decimals (trailing zeros trimmed, `-0` written as `0`), elements in a fixed
//! order, so the text is a pure function of the plan.
//!
//! Names: `floor`; `wall_<k>` (wall pieces, k from 1); `threshold_<k>` (one per doorway when enabled);
//! `lm_<category>_<k>` (landmarks, k from 1 per category); `obstacle_<k>`; sites `door_<roomA>_<roomB>` at each
//! doorway's centre (group 5, no collision); camera `overhead`; lights `sun`, `fill`; materials `floor`, `wall`,
//! `threshold`, `obstacle`, `lm_<category>`.

use super::catalogue::Shape;
use super::category::Category;
use super::error::SceneGenResult;
use super::furniture::{LowObstacle, PlacedItem};
use super::layout::{PlannedDoor, WALL_HALF_M, WALL_HEIGHT_M};
use super::xml::{Element, XmlError, XmlWriter};
use super::{round_4dp, SceneGenConfig, ScenePlan};

/// Half the depth (across the wall) of a door threshold [m]: it overhangs each wall face by 3 cm.
pub const THRESHOLD_HALF_DEPTH_M: f64 = WALL_HALF_M + 0.03;
/// MuJoCo's default vertical field of view of a camera [deg]; the overhead camera keeps it.
pub const CAMERA_FOVY_DEG: f64 = 45.0;
/// The overhead camera frames the plan's longer side with this factor of margin (1.1: 10 %).
pub const OVERHEAD_MARGIN: f64 = 1.1;
/// Friction of walls, floor, thresholds and obstacles (sliding, torsional, rolling), as written.
const SOLID_FRICTION: &str = "1.0 0.005 0.0001";
/// The floor plane's size: half-sizes x, y and grid spacing [m]. Only drawing reads it (every plane collides as an
/// infinite one); Mesa's software renderer draws a finite 100 m square with a 2 m grid in half the time of an
/// infinite plane (5 ms against 12 ms a 224x224 frame of a house, docs/logging.md "Camera").
const FLOOR_SIZE: &str = "50 50 2";

/// Formats a length or angle with at most four decimals.
pub fn num(x: f64) -> String {
    let mut s = format!("{:.4}", round_4dp(x));
    while s.ends_with('0') {
        s.pop();
    }
    if s.ends_with('.') {
        s.pop();
    }
    s
}

fn v2(a: [f64; 2]) -> String {
    format!("{} {}", num(a[0]), num(a[1]))
}

fn v3(a: [f64; 3]) -> String {
    format!("{} {} {}", num(a[0]), num(a[1]), num(a[2]))
}

/// The scene's MJCF text.
pub fn write(plan: &ScenePlan, cfg: &SceneGenConfig) -> SceneGenResult<String> {
    let mut xml = XmlWriter::new();
    write_header(&mut xml, plan)?;
    xml.open(&Element::new("mujoco").attr("model", &plan.id))?;
    xml.empty(&Element::new("compiler").attr("angle", "radian"))?;
    xml.blank_line();
    write_statistic(&mut xml, plan)?;
    xml.blank_line();
    write_visual(&mut xml)?;
    xml.blank_line();
    write_assets(&mut xml)?;
    xml.blank_line();
    xml.open(&Element::new("worldbody"))?;
    write_lights_and_camera(&mut xml, plan)?;
    write_floor_and_walls(&mut xml, plan)?;
    if cfg.thresholds {
        write_thresholds(&mut xml, &plan.layout.doors, cfg.threshold_height_m)?;
    }
    write_door_markers(&mut xml, plan)?;
    write_landmarks(&mut xml, plan)?;
    write_obstacles(&mut xml, &plan.furnishing.obstacles)?;
    xml.close()?;
    xml.close()?;
    Ok(xml.finish()?)
}

fn write_header(xml: &mut XmlWriter, plan: &ScenePlan) -> Result<(), XmlError> {
    let layout = &plan.layout;
    xml.comment_lines(&[
        format!(
            "gaitgap generated house {} (seed {}, index {}): {} rooms, {} doorways, {} landmarks.",
            plan.id,
            plan.seed,
            plan.index,
            layout.rooms.len(),
            layout.doors.len(),
            plan.furnishing.landmarks.len()
        ),
        "Written by gaitgap::scenegen; labels.json beside it names rooms, doorways and landmarks. World only: \
         robots are"
            .into(),
        format!(
            "attached by python_bridge/gaitgap_sim/scene.py. The origin is the centre of room {}, a free spot.",
            layout.rooms[layout.origin_room].name
        ),
    ])
}

/// Centre and extent for the viewer's default camera.
fn write_statistic(xml: &mut XmlWriter, plan: &ScenePlan) -> Result<(), XmlError> {
    let b = plan.layout.bounds;
    let extent = 0.5 * (b.size(0).powi(2) + b.size(1).powi(2)).sqrt();
    xml.empty(
        &Element::new("statistic")
            .attr("center", format!("{} 1", v2(b.center())))
            .attr("extent", num(extent)),
    )
}

fn write_visual(xml: &mut XmlWriter) -> Result<(), XmlError> {
    xml.open(&Element::new("visual"))?;
    xml.empty(
        &Element::new("headlight")
            .attr("diffuse", "0.6 0.6 0.6")
            .attr("ambient", "0.3 0.3 0.3")
            .attr("specular", "0 0 0"),
    )?;
    xml.empty(&Element::new("rgba").attr("haze", "0.15 0.25 0.35 1"))?;
    xml.empty(
        &Element::new("global")
            .attr("azimuth", "150")
            .attr("elevation", "-20"),
    )?;
    xml.close()
}

fn material(name: &str, rgba: &str) -> Element {
    Element::new("material")
        .attr("name", name)
        .attr("rgba", rgba)
}

/// Textures and materials: the fixed ones, then one per landmark category in [`Category::ALL`] order.
fn write_assets(xml: &mut XmlWriter) -> Result<(), XmlError> {
    xml.open(&Element::new("asset"))?;
    xml.empty(
        &Element::new("texture")
            .attr("name", "skybox")
            .attr("type", "skybox")
            .attr("builtin", "gradient")
            .attr("rgb1", "0.3 0.5 0.7")
            .attr("rgb2", "0 0 0")
            .attr("width", "512")
            .attr("height", "3072"),
    )?;
    xml.empty(
        &Element::new("texture")
            .attr("name", "checker")
            .attr("type", "2d")
            .attr("builtin", "checker")
            .attr("mark", "edge")
            .attr("rgb1", "0.2 0.3 0.4")
            .attr("rgb2", "0.1 0.2 0.3")
            .line_break()
            .attr("markrgb", "0.8 0.8 0.8")
            .attr("width", "300")
            .attr("height", "300"),
    )?;
    xml.empty(
        &Element::new("material")
            .attr("name", "floor")
            .attr("texture", "checker")
            .attr("texuniform", "true")
            .attr("texrepeat", "5 5")
            .attr("reflectance", "0.2"),
    )?;
    xml.empty(&material("wall", "0.75 0.72 0.68 1"))?;
    xml.empty(&material("threshold", "0.45 0.35 0.25 1"))?;
    xml.empty(&material("obstacle", "0.85 0.55 0.1 1"))?;
    for category in Category::ALL {
        xml.empty(&material(&category.material(), category.rgba()))?;
    }
    xml.close()
}

fn write_lights_and_camera(xml: &mut XmlWriter, plan: &ScenePlan) -> Result<(), XmlError> {
    let b = plan.layout.bounds;
    let c = b.center();
    // The overhead camera sees the whole plan (its longer side) with the margin.
    let span = b.size(0).max(b.size(1));
    let cam_height = OVERHEAD_MARGIN * (span / 2.0) / (CAMERA_FOVY_DEG / 2.0).to_radians().tan();
    xml.empty(
        &Element::new("light")
            .attr("name", "sun")
            .attr("pos", format!("{} 6", v2(c)))
            .attr("dir", "0 0 -1")
            .attr("directional", "true"),
    )?;
    xml.empty(
        &Element::new("light")
            .attr("name", "fill")
            .attr("pos", format!("{} 3", v2([c[0] + 2.0, c[1] - 2.0])))
            .attr("dir", "-0.5 0.5 -1")
            .attr("diffuse", "0.3 0.3 0.3")
            .attr("castshadow", "false"),
    )?;
    xml.empty(
        &Element::new("camera")
            .attr("name", "overhead")
            .attr("pos", format!("{} {}", v2(c), num(cam_height)))
            .attr("xyaxes", "1 0 0 0 1 0"),
    )
}

/// A solid box standing on the floor: centre `xy`, half extents `half_xy` and `half_height` [m].
fn floor_box(
    name: String,
    xy: [f64; 2],
    half_xy: [f64; 2],
    half_height: f64,
    material: &str,
) -> Element {
    Element::new("geom")
        .attr("name", name)
        .attr("type", "box")
        .attr("pos", format!("{} {}", v2(xy), num(half_height)))
        .attr("size", format!("{} {}", v2(half_xy), num(half_height)))
        .attr("material", material)
        .attr("friction", SOLID_FRICTION)
}

fn write_floor_and_walls(xml: &mut XmlWriter, plan: &ScenePlan) -> Result<(), XmlError> {
    xml.comment(
        "drawn as a 100 m square with a 2 m grid (an infinite plane costs software GL twice the frame time); collisions treat every plane as infinite. friction 1.0 (sliding).",
    )?;
    xml.empty(
        &Element::new("geom")
            .attr("name", "floor")
            .attr("type", "plane")
            .attr("size", FLOOR_SIZE)
            .attr("material", "floor")
            .attr("friction", SOLID_FRICTION),
    )?;
    xml.comment(&format!(
        "walls: {} m thick, {} m high, doorways cut out",
        num(2.0 * WALL_HALF_M),
        num(WALL_HEIGHT_M)
    ))?;
    for (k, (center, half)) in plan.layout.wall_pieces().iter().enumerate() {
        xml.empty(&floor_box(
            format!("wall_{}", k + 1),
            *center,
            *half,
            WALL_HEIGHT_M / 2.0,
            "wall",
        ))?;
    }
    Ok(())
}

/// One low box `height` [m] high across each doorway, [`THRESHOLD_HALF_DEPTH_M`] deep on each side of the wall.
fn write_thresholds(
    xml: &mut XmlWriter,
    doors: &[PlannedDoor],
    height: f64,
) -> Result<(), XmlError> {
    xml.comment(&format!(
        "door thresholds: {} m high, across each opening",
        num(height)
    ))?;
    for (k, door) in doors.iter().enumerate() {
        let ax = door.along.idx();
        let mut half = [0.0; 2];
        half[ax] = door.width / 2.0;
        half[1 - ax] = THRESHOLD_HALF_DEPTH_M;
        xml.empty(&floor_box(
            format!("threshold_{}", k + 1),
            door.center,
            half,
            height / 2.0,
            "threshold",
        ))?;
    }
    Ok(())
}

fn write_door_markers(xml: &mut XmlWriter, plan: &ScenePlan) -> Result<(), XmlError> {
    xml.comment("doorway markers (no collision)")?;
    for door in &plan.layout.doors {
        xml.empty(
            &Element::new("site")
                .attr("name", plan.door_name(door))
                .attr("pos", format!("{} 0.05", v2(door.center)))
                .attr("size", "0.05")
                .attr("rgba", "0.2 0.8 0.2 0.5")
                .attr("group", "5"),
        )?;
    }
    Ok(())
}

/// A landmark's `size`: a box is written as its axis-aligned world footprint (its yaw is a multiple of π/2), a
/// cylinder as radius and half height.
fn landmark_size(lm: &PlacedItem) -> String {
    match lm.shape {
        Shape::Box => v3([
            lm.footprint.size(0) / 2.0,
            lm.footprint.size(1) / 2.0,
            lm.half[2],
        ]),
        Shape::Cylinder => v2([lm.half[0], lm.half[2]]),
    }
}

fn write_landmarks(xml: &mut XmlWriter, plan: &ScenePlan) -> Result<(), XmlError> {
    xml.comment("landmarks")?;
    for (lm, name) in plan.furnishing.landmarks.iter().zip(&plan.landmark_names) {
        xml.empty(
            &Element::new("geom")
                .attr("name", name)
                .attr("type", lm.shape.as_str())
                .attr("pos", v3(lm.center))
                .attr("size", landmark_size(lm))
                .attr("material", lm.category.material()),
        )?;
    }
    Ok(())
}

fn write_obstacles(xml: &mut XmlWriter, obstacles: &[LowObstacle]) -> Result<(), XmlError> {
    if obstacles.is_empty() {
        return Ok(());
    }
    xml.comment("low obstacles")?;
    for (k, ob) in obstacles.iter().enumerate() {
        xml.empty(
            &Element::new("geom")
                .attr("name", format!("obstacle_{}", k + 1))
                .attr("type", "box")
                .attr("pos", v3(ob.center))
                .attr("size", v3(ob.half))
                .attr("material", "obstacle")
                .attr("friction", SOLID_FRICTION),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_are_fixed_and_trimmed() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(-0.00001), "0");
        assert_eq!(num(1.23456), "1.2346");
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(-2.05), "-2.05");
    }
}
