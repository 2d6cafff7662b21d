//! The top-down stage map: the sensor, its field of view (70°, 0.5–4.5 m), each output camera's
//! view across the floor, and each performer as a dot with its slot number, ringed when they are
//! about to leave the tracked area.

use egui::{Color32, Pos2, RichText, Stroke, Vec2};
use glam::Vec2 as V2;
use shared::avatar::mannequin::SLOT_COLORS;
use shared::look::{Framing, Projection};
use shared::show::CalibrationSettings;
use shared::{JointId, SlotState};

use super::OperatorView;

/// The Kinect v2's horizontal field of view, degrees.
pub const FIELD_OF_VIEW_DEG: f32 = 70.0;
/// Its depth range, metres.
pub const RANGE_M: (f32, f32) = (0.5, 4.5);
/// A performer this close to an edge of the tracked area is about to leave it, metres.
pub const EDGE_WARNING_M: f32 = 0.4;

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
    let (sensor, facing) = sensor_on_floor(calibration);
    let rel = point - sensor;
    let ahead = rel.dot(facing);
    let side = facing.perp_dot(rel);
    (rel.length(), side.atan2(ahead))
}

/// Whether a performer at `point` is within [`EDGE_WARNING_M`] of leaving the tracked area.
pub fn near_an_edge(calibration: &CalibrationSettings, point: V2) -> bool {
    let (range, angle) = seen_from_sensor(calibration, point);
    let half = (FIELD_OF_VIEW_DEG / 2.0).to_radians();
    let to_side_m = (half - angle.abs()) * range;
    range < RANGE_M.0 + EDGE_WARNING_M
        || range > RANGE_M.1 - EDGE_WARNING_M
        || to_side_m < EDGE_WARNING_M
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
    let width = ui.available_width().min(900.0);
    let height = (ui.available_height() - 160.0).clamp(240.0, width * 0.75);
    let (response, painter) = ui.allocate_painter(Vec2::new(width, height), egui::Sense::hover());
    let rect = response.rect;
    painter.rect_filled(rect, 8.0, Color32::from_gray(24));

    // 8 m wide and 6 m deep around the sensor's field of view, sensor near the bottom.
    let (sensor, facing) = sensor_on_floor(&calibration);
    let scale = (rect.width() / 8.0).min(rect.height() / 5.6);
    let centre = sensor + facing * 2.5;
    let to_screen = |p: V2| -> Pos2 {
        let d = p - centre;
        // +Z (toward the audience) is down the screen, so the sensor sits at the bottom.
        rect.center() + Vec2::new(d.x, d.y) * scale
    };

    let half = (FIELD_OF_VIEW_DEG / 2.0).to_radians();
    let steps = 14;
    let dir = |t: f32| {
        let angle = -half + 2.0 * half * t;
        let (s, c) = angle.sin_cos();
        // Rotate the facing by the angle.
        V2::new(facing.x * c - facing.y * s, facing.x * s + facing.y * c)
    };
    let fill = Color32::from_rgba_unmultiplied(60, 120, 200, 50);
    for i in 0..steps {
        let (a, b) = (
            dir(i as f32 / steps as f32),
            dir((i + 1) as f32 / steps as f32),
        );
        let quad = vec![
            to_screen(sensor + a * RANGE_M.0),
            to_screen(sensor + a * RANGE_M.1),
            to_screen(sensor + b * RANGE_M.1),
            to_screen(sensor + b * RANGE_M.0),
        ];
        painter.add(egui::Shape::convex_polygon(quad, fill, Stroke::NONE));
    }
    let edge = Stroke::new(2.0, Color32::from_rgb(90, 150, 230));
    let mut outline: Vec<Pos2> = (0..=steps)
        .map(|i| to_screen(sensor + dir(i as f32 / steps as f32) * RANGE_M.1))
        .collect();
    outline.extend(
        (0..=steps)
            .rev()
            .map(|i| to_screen(sensor + dir(i as f32 / steps as f32) * RANGE_M.0)),
    );
    painter.add(egui::Shape::closed_line(outline, edge));
    // Each output's camera: its picture's edges across the floor, named where it looks.
    let clipped = painter.with_clip_rect(rect);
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
            format!("{} camera", output.name),
            egui::FontId::proportional(15.0),
            Color32::from_rgb(230, 180, 60),
        );
    }
    painter.circle_filled(to_screen(sensor), 9.0, Color32::WHITE);
    painter.text(
        to_screen(sensor) + Vec2::new(0.0, 16.0),
        egui::Align2::CENTER_TOP,
        "sensor",
        egui::FontId::proportional(15.0),
        Color32::WHITE,
    );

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
            let color =
                SLOT_COLORS[usize::from(slot.index) % SLOT_COLORS.len()].map(|c| (c * 255.0) as u8);
            let at = to_screen(floor);
            let warn = near_an_edge(&calibration, floor);
            if warn {
                painter.circle_stroke(at, 19.0, Stroke::new(4.0, Color32::YELLOW));
            }
            painter.circle_filled(at, 14.0, Color32::from_rgb(color[0], color[1], color[2]));
            painter.text(
                at,
                egui::Align2::CENTER_CENTER,
                format!("{}", slot.index + 1),
                egui::FontId::proportional(16.0),
                Color32::WHITE,
            );
            let (range, angle) = seen_from_sensor(&calibration, floor);
            lines.push((
                format!(
                    "Slot {}: {range:.1} m from the sensor, {:.0}° off its axis{}",
                    slot.index + 1,
                    angle.to_degrees(),
                    if warn {
                        " — about to leave the tracked area"
                    } else {
                        ""
                    }
                ),
                warn,
            ));
        }
    }
    ui.label(
        RichText::new(
            "White: the sensor. Blue: what it sees (70°, 0.5–4.5 m). Yellow ring: about to leave.",
        )
        .color(Color32::from_gray(190)),
    );
    if lines.is_empty() {
        ui.label("Nobody on stage.");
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

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable as _;
    use glam::Vec3;

    use super::super::Panel;
    use super::super::test_support::{harness, live_view};
    use super::*;

    #[test]
    fn the_sensor_looks_upstage_and_edges_are_flagged() {
        let calibration = CalibrationSettings::default();
        let (at, facing) = sensor_on_floor(&calibration);
        assert!(at.length() < 1e-6 && (facing - V2::new(0.0, -1.0)).length() < 1e-6);
        assert!(!near_an_edge(&calibration, V2::new(0.0, -2.5)));
        assert!(near_an_edge(&calibration, V2::new(0.0, -4.3)), "too far");
        assert!(near_an_edge(&calibration, V2::new(0.0, -0.6)), "too near");
        // 2 m out, the field is ±1.4 m wide: 1.2 m to the side is 0.2 m from its edge.
        assert!(near_an_edge(&calibration, V2::new(1.2, -2.0)));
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

    #[test]
    fn performers_are_listed_with_their_distance() {
        let mut view = live_view();
        if let Some(frame) = view.latest.as_mut() {
            let mut joints = [shared::StageJoint::default(); JointId::COUNT];
            joints[JointId::SpineBase.index()].position_m = Vec3::new(0.0, 0.9, -2.0);
            frame.slots[0].joints = Some(joints);
            joints[JointId::SpineBase.index()].position_m = Vec3::new(0.0, 0.9, -4.4);
            frame.slots[2].joints = Some(joints);
        }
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
