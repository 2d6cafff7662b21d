//! The top-down stage map: the sensors and what each sees on the floor (the one sensor, 70°,
//! 0.5–4.5 m, or each sensor node where the walk placed it, as its node describes it; where
//! views overlap the blue is deeper), each output camera's view across the floor, and each
//! performer as a dot with its slot number, ringed when no sensor sees them well inside its view.

use egui::{Color32, Pos2, RichText, Stroke, Vec2};
use glam::Vec2 as V2;
use shared::look::{Framing, Projection};
use shared::nodes::NodesStatus;
use shared::show::CalibrationSettings;
use shared::{JointId, SlotState};

use super::OperatorView;
use crate::texts::{Texts, tr};

/// The Kinect v2's horizontal field of view, degrees.
pub const FIELD_OF_VIEW_DEG: f32 = 70.0;
/// Its depth range, metres.
pub const RANGE_M: (f32, f32) = (0.5, 4.5);
/// A performer this close to an edge of the tracked area is about to leave it, metres.
pub const EDGE_WARNING_M: f32 = 0.4;

/// A sensor as the map draws it: where it stands on the floor, which way it looks, and what
/// it sees.
#[derive(Clone, Debug, PartialEq)]
pub struct MapSensor {
    /// Its name ("sensor", or the node's).
    pub name: String,
    /// Stage x and z, metres.
    pub position: V2,
    /// A unit vector along the floor.
    pub facing: V2,
    /// Horizontal field of view, degrees.
    pub fov_deg: f32,
    /// Nearest and farthest it tracks, metres.
    pub range_m: (f32, f32),
}

impl MapSensor {
    /// Distance from the sensor and the angle off its axis (radians) of a floor point.
    pub fn seen(&self, point: V2) -> (f32, f32) {
        let rel = point - self.position;
        (
            rel.length(),
            self.facing.perp_dot(rel).atan2(rel.dot(self.facing)),
        )
    }

    /// Whether `point` is in its view, and how far inside from the nearest edge, metres.
    pub fn inside_by(&self, point: V2) -> Option<f32> {
        let (range, angle) = self.seen(point);
        let half = (self.fov_deg / 2.0).to_radians();
        let to_side = (half - angle.abs()) * range;
        let margin = (range - self.range_m.0)
            .min(self.range_m.1 - range)
            .min(to_side);
        (margin >= 0.0).then_some(margin)
    }
}

/// The sensors feeding the show: each node a walk placed (when the nodes feed it), else the one
/// sensor where the calibration puts it.
pub fn sensors_on_map(
    calibration: &CalibrationSettings,
    nodes: Option<&NodesStatus>,
) -> Vec<MapSensor> {
    match nodes {
        Some(nodes) => nodes
            .nodes
            .iter()
            .filter_map(|node| {
                let on_stage = node.on_stage?;
                let view = node
                    .view
                    .unwrap_or(shared::nodes::NodeSensor::Replay.typical_view());
                Some(MapSensor {
                    name: node.name.clone(),
                    position: V2::from_array(on_stage.position_m),
                    facing: V2::from_array(on_stage.facing).normalize_or(V2::new(0.0, -1.0)),
                    fov_deg: view.fov_deg,
                    range_m: (view.near_m, view.far_m),
                })
            })
            .collect(),
        None => {
            let (position, facing) = sensor_on_floor(calibration);
            vec![MapSensor {
                // not words: replaced by the map's own word for it where it is drawn.
                name: String::new(),
                position,
                facing,
                fov_deg: FIELD_OF_VIEW_DEG,
                range_m: RANGE_M,
            }]
        }
    }
}

/// Where the sensor stands on the floor and which way it looks, in stage space (x, z).
pub fn sensor_on_floor(calibration: &CalibrationSettings) -> (V2, V2) {
    let yaw = calibration.yaw_deg.to_radians();
    let mirror = if calibration.mirror { -1.0 } else { 1.0 };
    let position = V2::new(calibration.offset_m[0] * mirror, calibration.offset_m[2]);
    // The sensor's +Z is the stage's −Z, turned by the yaw (see the bridge's calibrate).
    let facing = V2::new(-yaw.sin() * mirror, -yaw.cos());
    (position, facing)
}

/// Distance along the sensor's axis and the angle off it (radians) of a floor point.
pub fn seen_from_sensor(calibration: &CalibrationSettings, point: V2) -> (f32, f32) {
    sensors_on_map(calibration, None)[0].seen(point)
}

/// Whether a performer at `point` is within [`EDGE_WARNING_M`] of leaving what the sensors
/// see: no sensor has them further inside its view than that.
pub fn near_an_edge(sensors: &[MapSensor], point: V2) -> bool {
    sensors
        .iter()
        .filter_map(|sensor| sensor.inside_by(point))
        .fold(-1.0f32, f32::max)
        < EDGE_WARNING_M
}

/// The aspect a frustum is drawn for when the output's picture fills whatever it is shown on.
const ASSUMED_ASPECT: f32 = 16.0 / 9.0;

/// An output camera's view on the floor, seen from above: where the eye is and its picture's
/// left and right edges as lines `(from, to)` in stage space (x, z), `length_m` long.
pub fn frustum_on_floor(framing: &Framing, length_m: f32) -> [(V2, V2); 2] {
    let eye = V2::new(framing.eye_m[0], framing.eye_m[2]);
    let target = V2::new(framing.target_m[0], framing.target_m[2]);
    let ahead = (target - eye).try_normalize().unwrap_or(V2::new(0.0, -1.0));
    let side = V2::new(-ahead.y, ahead.x);
    let aspect = framing.aspect.unwrap_or(ASSUMED_ASPECT);
    // A mirrored picture shows the same part of the stage.
    match framing.projection {
        Projection::Perspective { fov_y_deg } => {
            let half = ((fov_y_deg.to_radians() / 2.0).tan() * aspect).atan();
            let (s, c) = half.sin_cos();
            [
                (eye, eye + (ahead * c + side * s) * length_m),
                (eye, eye + (ahead * c - side * s) * length_m),
            ]
        }
        Projection::Orthographic { height_m } => {
            let half_width = height_m * aspect / 2.0;
            [1.0, -1.0].map(|sign| {
                let from = eye + side * half_width * sign;
                (from, from + ahead * length_m)
            })
        }
    }
}

/// The map and a line per performer below it.
pub fn stage_map_ui(ui: &mut egui::Ui, view: &OperatorView) {
    let calibration = view
        .show
        .as_ref()
        .map(|s| s.calibration)
        .unwrap_or_default();
    let nodes = view.status.as_ref().and_then(|s| s.nodes.as_deref());
    let sensors = sensors_on_map(&calibration, nodes);
    let width = ui.available_width().min(900.0);
    let height = (ui.available_height() - 160.0).clamp(240.0, width * 0.75);
    let (response, painter) = ui.allocate_painter(Vec2::new(width, height), egui::Sense::hover());
    let rect = response.rect;
    painter.rect_filled(rect, 8.0, Color32::from_gray(24));

    // Everything the sensors see, at least 8 m wide and 5.6 m deep, +Z (toward the audience)
    // down the screen.
    let steps = 14;
    let wedge = |sensor: &MapSensor| -> Vec<(V2, V2)> {
        let half = (sensor.fov_deg / 2.0).to_radians();
        (0..=steps)
            .map(|i| {
                let angle = -half + 2.0 * half * i as f32 / steps as f32;
                let (s, c) = angle.sin_cos();
                let f = sensor.facing;
                let dir = V2::new(f.x * c - f.y * s, f.x * s + f.y * c);
                (
                    sensor.position + dir * sensor.range_m.0,
                    sensor.position + dir * sensor.range_m.1,
                )
            })
            .collect()
    };
    let wedges: Vec<Vec<(V2, V2)>> = sensors.iter().map(wedge).collect();
    let (mut low, mut high) = (V2::splat(f32::INFINITY), V2::splat(f32::NEG_INFINITY));
    for (sensor, points) in sensors.iter().zip(&wedges) {
        for p in points
            .iter()
            .flat_map(|(a, b)| [*a, *b])
            .chain([sensor.position])
        {
            (low, high) = (low.min(p), high.max(p));
        }
    }
    if !low.is_finite() {
        (low, high) = (V2::new(-4.0, -5.0), V2::new(4.0, 0.6));
    }
    let centre = (low + high) / 2.0;
    let extent = (high - low).max(V2::new(8.0, 5.6)) + V2::splat(1.0);
    let scale = (rect.width() / extent.x).min(rect.height() / extent.y);
    let to_screen = |p: V2| -> Pos2 {
        let d = p - centre;
        rect.center() + Vec2::new(d.x, d.y) * scale
    };

    let fill = Color32::from_rgba_unmultiplied(60, 120, 200, 50);
    let edge = Stroke::new(2.0, Color32::from_rgb(90, 150, 230));
    let clipped = painter.with_clip_rect(rect);
    for points in &wedges {
        for pair in points.windows(2) {
            let quad = vec![
                to_screen(pair[0].0),
                to_screen(pair[0].1),
                to_screen(pair[1].1),
                to_screen(pair[1].0),
            ];
            clipped.add(egui::Shape::convex_polygon(quad, fill, Stroke::NONE));
        }
        let mut outline: Vec<Pos2> = points.iter().map(|(_, far)| to_screen(*far)).collect();
        outline.extend(points.iter().rev().map(|(near, _)| to_screen(*near)));
        clipped.add(egui::Shape::closed_line(outline, edge));
    }
    // Each output's camera: its picture's edges across the floor, named where it looks.
    let outputs = view
        .show
        .as_ref()
        .map(|s| s.stage_outputs.all().to_vec())
        .unwrap_or_default();
    for output in &outputs {
        let stroke = Stroke::new(2.0, Color32::from_rgb(230, 180, 60));
        for (from, to) in frustum_on_floor(&output.framing, 14.0) {
            clipped.line_segment([to_screen(from), to_screen(to)], stroke);
        }
        let target = V2::new(output.framing.target_m[0], output.framing.target_m[2]);
        clipped.text(
            to_screen(target),
            egui::Align2::CENTER_BOTTOM,
            tr!(view.texts, "map-camera", name = output.name.as_str()),
            egui::FontId::proportional(15.0),
            Color32::from_rgb(230, 180, 60),
        );
    }
    for sensor in &sensors {
        clipped.circle_filled(to_screen(sensor.position), 9.0, Color32::WHITE);
        clipped.text(
            to_screen(sensor.position) + Vec2::new(0.0, 16.0),
            egui::Align2::CENTER_TOP,
            if sensor.name.is_empty() {
                tr!(view.texts, "map-sensor")
            } else {
                sensor.name.clone()
            },
            egui::FontId::proportional(15.0),
            Color32::WHITE,
        );
    }

    let lines = performers_on_map(&clipped, &to_screen, view, &sensors, nodes.is_some());
    let legend = legend(&view.texts, nodes);
    ui.label(RichText::new(legend).color(Color32::from_gray(190)));
    if lines.is_empty() {
        ui.label(tr!(view.texts, "map-nobody"));
    }
    for (line, warn) in lines {
        let color = if warn {
            Color32::YELLOW
        } else {
            Color32::from_gray(220)
        };
        ui.label(RichText::new(line).color(color));
    }
}

/// Each performer as a dot on the map, and a line saying where they are.
fn performers_on_map(
    painter: &egui::Painter,
    to_screen: &impl Fn(V2) -> Pos2,
    view: &OperatorView,
    sensors: &[MapSensor],
    fed_by_nodes: bool,
) -> Vec<(String, bool)> {
    let calibration = view
        .show
        .as_ref()
        .map(|s| s.calibration)
        .unwrap_or_default();
    let texts = &view.texts;
    let mut lines = Vec::new();
    if let Some(frame) = &view.latest {
        for slot in &frame.slots {
            if slot.state == SlotState::Empty {
                continue;
            }
            let Some(joint) = slot.joint(JointId::SpineBase) else {
                continue;
            };
            let floor = V2::new(joint.position_m.x, joint.position_m.z);
            let at = to_screen(floor);
            let warn = near_an_edge(sensors, floor);
            if warn {
                painter.circle_stroke(at, 19.0, Stroke::new(4.0, Color32::YELLOW));
            }
            painter.circle_filled(at, 14.0, super::slot_color(slot.index));
            painter.text(
                at,
                egui::Align2::CENTER_CENTER,
                format!("{}", slot.index + 1),
                egui::FontId::proportional(16.0),
                Color32::WHITE,
            );
            let whereabouts = if fed_by_nodes {
                let seeing: Vec<&str> = sensors
                    .iter()
                    .filter(|s| s.inside_by(floor).is_some())
                    .map(|s| s.name.as_str())
                    .collect();
                if seeing.is_empty() {
                    tr!(texts, "map-seen-by-none")
                } else {
                    tr!(texts, "map-seen-by", sensors = seeing.join(", "))
                }
            } else {
                let (range, angle) = seen_from_sensor(&calibration, floor);
                tr!(
                    texts,
                    "map-from-sensor",
                    range_m = texts.decimal(f64::from(range), 1),
                    angle_deg = format!("{:.0}", angle.to_degrees())
                )
            };
            let number = slot.index + 1;
            let line = if warn {
                tr!(
                    texts,
                    "map-slot-leaving",
                    number = number,
                    whereabouts = whereabouts
                )
            } else {
                tr!(
                    texts,
                    "map-slot",
                    number = number,
                    whereabouts = whereabouts
                )
            };
            lines.push((line, warn));
        }
    }
    lines
}

/// What the map's colours mean, and which nodes it cannot draw yet.
fn legend(texts: &Texts, nodes: Option<&NodesStatus>) -> String {
    match nodes {
        Some(status) => {
            let unplaced: Vec<&str> = status
                .nodes
                .iter()
                .filter(|n| n.on_stage.is_none())
                .map(|n| n.name.as_str())
                .collect();
            if unplaced.is_empty() {
                tr!(texts, "map-legend-nodes")
            } else {
                tr!(
                    texts,
                    "map-legend-nodes-unplaced",
                    nodes = unplaced.join(", ")
                )
            }
        }
        None => tr!(texts, "map-legend-sensor"),
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;
    use glam::Vec3;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view, quiet_status};
    use super::*;

    #[test]
    fn the_sensor_looks_upstage_and_edges_are_flagged() {
        let calibration = CalibrationSettings::default();
        let (at, facing) = sensor_on_floor(&calibration);
        assert!(at.length() < 1e-6 && (facing - V2::new(0.0, -1.0)).length() < 1e-6);
        let sensors = sensors_on_map(&calibration, None);
        assert!(!near_an_edge(&sensors, V2::new(0.0, -2.5)));
        assert!(near_an_edge(&sensors, V2::new(0.0, -4.3)), "too far");
        assert!(near_an_edge(&sensors, V2::new(0.0, -0.6)), "too near");
        // 2 m out, the field is ±1.4 m wide: 1.2 m to the side is 0.2 m from its edge.
        assert!(near_an_edge(&sensors, V2::new(1.2, -2.0)));
        assert!(near_an_edge(&sensors, V2::new(3.0, -2.0)), "outside");
        let (range, angle) = seen_from_sensor(&calibration, V2::new(1.0, -1.0));
        assert!((range - 2f32.sqrt()).abs() < 1e-5);
        assert!((angle.abs().to_degrees() - 45.0).abs() < 1e-3);
        // Turned 90°, the sensor looks along −X.
        let turned = CalibrationSettings {
            yaw_deg: 90.0,
            ..calibration
        };
        assert!((sensor_on_floor(&turned).1 - V2::new(-1.0, 0.0)).length() < 1e-6);
    }

    /// Puts the live view's two performers (slots 1 and 3) with their hips at `hips`.
    fn place_hips(view: &mut OperatorView, hips: [Vec3; 2]) {
        if let Some(frame) = view.latest.as_mut() {
            for (slot, at) in [0, 2].into_iter().zip(hips) {
                let mut joints = [shared::StageJoint::default(); JointId::COUNT];
                joints[JointId::SpineBase.index()].position_m = at;
                frame.slots[slot].joints = Some(joints);
            }
        }
    }

    #[test]
    fn performers_are_listed_with_their_distance() {
        let mut view = live_view();
        place_hips(
            &mut view,
            [Vec3::new(0.0, 0.9, -2.0), Vec3::new(0.0, 0.9, -4.4)],
        );
        let h = harness(view, Panel::StageMap, egui::vec2(1024.0, 768.0));
        assert!(
            h.query_by_label("Slot 1: 2.0 m from the sensor, 0° off its axis")
                .is_some()
        );
        assert!(
            h.query_by_label_contains("Slot 3: 4.4 m from the sensor")
                .is_some()
        );
        assert!(
            h.query_by_label_contains("about to leave the tracked area")
                .is_some()
        );
    }

    fn node(name: &str, at: [f32; 2], facing: [f32; 2]) -> shared::nodes::NodeReport {
        shared::nodes::NodeReport {
            name: name.to_owned(),
            present: true,
            frames_per_s: 30.0,
            clock_offset_ms: 0.0,
            lost: 0,
            bodies: 1,
            since_s: 5.0,
            placed: shared::nodes::NodePlaced::Reference,
            disagreement_mm: None,
            view: Some(shared::nodes::NodeSensor::KinectV2.typical_view()),
            on_stage: Some(shared::nodes::NodeOnStage {
                position_m: at,
                facing,
            }),
        }
    }

    fn three_nodes() -> NodesStatus {
        let mut unplaced = node("spare", [0.0, 0.0], [0.0, -1.0]);
        unplaced.on_stage = None;
        NodesStatus {
            nodes: vec![
                node("front", [0.0, 0.0], [0.0, -1.0]),
                node("left", [-6.0, -4.5], [1.0, 0.0]),
                node("right", [6.0, -4.5], [-1.0, 0.0]),
                unplaced,
            ],
            ..Default::default()
        }
    }

    #[test]
    fn with_nodes_a_performer_warned_of_is_one_no_node_sees_well() {
        let nodes = three_nodes();
        let sensors = sensors_on_map(&CalibrationSettings::default(), Some(&nodes));
        assert_eq!(
            sensors.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
            ["front", "left", "right"],
            "the unplaced node is not drawn"
        );
        // At the front's far edge but well inside the left wing's view: not about to leave.
        let far_for_front = V2::new(-2.0, -4.0);
        assert!(
            sensors[0]
                .inside_by(far_for_front)
                .is_some_and(|m| m < EDGE_WARNING_M)
        );
        assert!(!near_an_edge(&sensors, far_for_front));
        // Upstage of everyone's view: warned.
        assert!(near_an_edge(&sensors, V2::new(0.0, -8.0)));
    }

    #[test]
    fn the_map_draws_every_placed_node_and_says_who_sees_each_performer() {
        let mut view = live_view();
        view.status.get_or_insert_with(quiet_status).nodes = Some(Box::new(three_nodes()));
        place_hips(
            &mut view,
            [Vec3::new(-2.0, 0.9, -4.0), Vec3::new(0.0, 0.9, -9.0)],
        );
        let h = harness(view, Panel::StageMap, egui::vec2(1024.0, 768.0));
        assert!(h.query_by_label("Slot 1: seen by front, left").is_some());
        assert!(
            h.query_by_label("Slot 3: seen by no sensor — about to leave the tracked area")
                .is_some()
        );
        assert!(
            h.query_by_label_contains("Not on the map until a walk places them: spare.")
                .is_some()
        );
    }

    #[test]
    fn an_output_camera_s_view_opens_toward_its_target() {
        let front = shared::look::FramingPreset::Front.framing();
        let [left, right] = frustum_on_floor(&front, 10.0);
        // From the eye (z 3.2) upstage, spreading to both sides symmetrically.
        assert_eq!(left.0, V2::new(0.0, 3.2));
        assert!(left.1.y < -4.0 && right.1.y < -4.0);
        assert!((left.1.x + right.1.x).abs() < 1e-4 && left.1.x.abs() > 3.0);
        // A flat view's edges are parallel, its picture's width apart.
        let flat = shared::look::FramingPreset::Flat.framing();
        let [a, b] = frustum_on_floor(&flat, 10.0);
        assert!(((a.0 - b.0).length() - 2.6 * 16.0 / 9.0).abs() < 1e-4);
        assert!(((a.1 - a.0) - (b.1 - b.0)).length() < 1e-4);
    }
}
