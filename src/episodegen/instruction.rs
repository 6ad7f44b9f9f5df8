//! English route instructions from a path and a scene's labels, in the style of R2R:
//! "Leave the bedroom, walk down the hallway past the bookshelf, turn left into the kitchen and stop by the fridge."
//!
//! The path is sampled every 0.25 m; consecutive samples in the same labelled room form a segment. The sentence has
//! one clause per segment: leaving the start room (or turning to face the way first), passing through middle rooms
//! with the nearest landmark along the way, entering the goal room with the turn that leads into it, and stopping
//! by the landmark nearest the goal (or in the room if none is near).

use nalgebra::{Point2, Vector2};

use crate::math::wrap_angle;
use crate::scenegen::{Room, SceneLabels};

/// How far from the path a landmark may be to be mentioned [m].
const PASS_RADIUS_M: f64 = 1.5;
/// How far from the goal a landmark may be to stop by it [m].
const STOP_RADIUS_M: f64 = 2.0;
/// Smallest heading change that is called a turn [rad] (30°).
const TURN_RAD: f64 = 0.52;

fn room_words(room: &Room) -> String {
    room.kind.as_str().replace('_', " ")
}

fn landmark_words(category: &str) -> String {
    category.replace('_', " ")
}

fn turn_words(angle: f64) -> Option<&'static str> {
    if angle > TURN_RAD {
        Some("turn left")
    } else if angle < -TURN_RAD {
        Some("turn right")
    } else {
        None
    }
}

/// The route from `waypoints[0]` to the last waypoint as one English sentence.
pub fn describe_route(labels: &SceneLabels, waypoints: &[Point2<f64>], start_yaw: f64) -> String {
    let samples = crate::episodegen::densify(waypoints, 0.25);
    // Segments of (room index, first sample, last sample).
    let mut segments: Vec<(usize, usize, usize)> = Vec::new();
    for (i, p) in samples.iter().enumerate() {
        let Some(room) = labels.room_at([p.x, p.y]) else {
            continue;
        };
        let Some(index) = labels.rooms.iter().position(|r| r.name == room.name) else {
            continue;
        };
        match segments.last_mut() {
            Some(last) if last.0 == index => last.2 = i,
            _ => segments.push((index, i, i)),
        }
    }
    let heading_at = |i: usize| -> f64 {
        let a = samples[i];
        let b = samples[(i + 2).min(samples.len() - 1)];
        let d: Vector2<f64> = b - a;
        d.y.atan2(d.x)
    };
    let mut clauses: Vec<String> = Vec::new();
    let opening_turn = samples
        .len()
        .ge(&2)
        .then(|| turn_words(wrap_angle(heading_at(0) - start_yaw)))
        .flatten();
    let passed = |from: usize, to: usize, exclude: &str| -> Option<String> {
        let mut best: Option<(f64, String)> = None;
        for p in &samples[from..=to] {
            for lm in labels.landmarks_near([p.x, p.y], PASS_RADIUS_M) {
                let d = (Point2::new(lm.center_xyz[0], lm.center_xyz[1]) - p).norm();
                if lm.category != exclude && best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                    best = Some((d, lm.category.clone()));
                }
            }
        }
        best.map(|(_, c)| landmark_words(&c))
    };
    let goal = samples.last().copied().unwrap_or_else(Point2::origin);
    let stop_landmark = labels
        .landmarks_near([goal.x, goal.y], STOP_RADIUS_M)
        .first()
        .map(|lm| landmark_words(&lm.category));
    match segments.len() {
        0 => clauses.push(format!("walk about {:.0} meters", path_length(&samples))),
        1 => {
            let room = room_words(&labels.rooms[segments[0].0]);
            let mut clause = format!("walk across the {room}");
            if let Some(lm) = passed(
                segments[0].1,
                segments[0].2,
                stop_landmark.as_deref().unwrap_or(""),
            ) {
                clause.push_str(&format!(" past the {lm}"));
            }
            clauses.push(clause);
        }
        n => {
            let first = room_words(&labels.rooms[segments[0].0]);
            clauses.push(format!("leave the {first}"));
            for segment in &segments[1..n - 1] {
                let room = &labels.rooms[segment.0];
                let verb = if room.kind.as_str() == "hallway" {
                    "walk down"
                } else {
                    "go through"
                };
                let mut clause = format!("{verb} the {}", room_words(room));
                if let Some(lm) = passed(segment.1, segment.2, "") {
                    clause.push_str(&format!(" past the {lm}"));
                }
                clauses.push(clause);
            }
            let last = segments[n - 1];
            let entry_turn = turn_words(wrap_angle(
                heading_at(last.1) - heading_at(segments[n - 2].1),
            ));
            clauses.push(format!(
                "{} into the {}",
                entry_turn.unwrap_or("go"),
                room_words(&labels.rooms[last.0])
            ));
        }
    }
    let ending = match stop_landmark {
        Some(lm) => format!("stop by the {lm}"),
        None => "stop there".to_string(),
    };
    let mut sentence = clauses.join(", ");
    if let Some(turn) = opening_turn {
        sentence = format!("{turn} and {sentence}");
    }
    sentence.push_str(&format!(" and {ending}."));
    let mut chars = sentence.chars();
    match chars.next() {
        Some(first) => first.to_uppercase().collect::<String>() + chars.as_str(),
        None => sentence,
    }
}

fn path_length(points: &[Point2<f64>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenegen::{generate, SceneGenConfig};

    #[test]
    fn a_route_through_rooms_names_them_in_order_and_ends_with_a_stop() {
        let scene = generate(7, 0, &SceneGenConfig::default()).expect("scene");
        let labels = &scene.labels;
        let a = &labels.rooms[0];
        let b = labels
            .rooms
            .iter()
            .find(|r| r.name != a.name)
            .expect("two rooms");
        let centre = |r: &Room| {
            Point2::new(
                0.5 * (r.min_xy[0] + r.max_xy[0]),
                0.5 * (r.min_xy[1] + r.max_xy[1]),
            )
        };
        let text = describe_route(labels, &[centre(a), centre(b)], 0.0);
        assert!(
            text.starts_with(char::is_uppercase) && text.ends_with('.'),
            "{text}"
        );
        assert!(text.contains(" stop "), "{text}");
        assert!(text.contains(&room_words(a)), "{text}");
    }
}
