//! What the stage draws for a frame, as plain data the GPU code uploads: the seed's skeleton
//! view (a cube per joint, a line per bone, coloured by tracking state), the floor, and where the
//! slot labels go.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use shared::{JointId, StageFrame, TrackingState};

/// One cube of the skeleton view.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct CubeInstance {
    /// Centre in stage space, metres.
    pub centre_m: [f32; 3],
    /// Half the edge length, metres.
    pub half_size_m: f32,
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// One end of a line.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LineVertex {
    /// Position in stage space, metres.
    pub position_m: [f32; 3],
    /// Padding to keep the colour 16-byte aligned for the GPU.
    pub _pad: f32,
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// A slot number to show above a performer's head.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotLabel {
    /// The slot's index (shown as index + 1).
    pub slot_index: u8,
    /// A point just above the head, stage space.
    pub anchor_m: Vec3,
    /// 0..1, follows the slot's visibility.
    pub opacity: f32,
}

/// Everything drawn for one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneDraw {
    /// Joint cubes.
    pub cubes: Vec<CubeInstance>,
    /// Bone lines, as pairs of vertices.
    pub lines: Vec<LineVertex>,
    /// Slot labels.
    pub labels: Vec<SlotLabel>,
}

/// The clear colour of the stage (linear RGB): a dark blue-black, so a projector shows black.
pub const BACKGROUND: [f64; 3] = [0.004, 0.005, 0.012];

/// Colour of a tracked joint or bone (linear RGB; shows as bright green).
pub const TRACKED_COLOR: [f32; 3] = [0.05, 0.85, 0.12];
/// Colour of an inferred joint or bone (shows as yellow).
pub const INFERRED_COLOR: [f32; 3] = [0.95, 0.75, 0.02];

const FLOOR_COLOR: [f32; 3] = [0.03, 0.035, 0.05];

fn state_color(state: TrackingState) -> Option<[f32; 3]> {
    match state {
        TrackingState::Tracked => Some(TRACKED_COLOR),
        TrackingState::Inferred => Some(INFERRED_COLOR),
        TrackingState::NotTracked => None,
    }
}

fn fade(color: [f32; 3], visibility: f32) -> [f32; 4] {
    // The stage is drawn opaque: fading is a blend toward the background.
    let v = visibility.clamp(0.0, 1.0);
    let bg = BACKGROUND.map(|c| c as f32);
    [
        bg[0] + (color[0] - bg[0]) * v,
        bg[1] + (color[1] - bg[1]) * v,
        bg[2] + (color[2] - bg[2]) * v,
        1.0,
    ]
}

/// The skeleton view of every visible slot.
pub fn skeleton_scene(frame: &StageFrame) -> SceneDraw {
    let mut draw = SceneDraw::default();
    for slot in &frame.slots {
        let Some(joints) = slot.joints.as_ref() else {
            continue;
        };
        if slot.visibility <= 0.0 {
            continue;
        }
        for joint in joints {
            let Some(color) = state_color(joint.state) else {
                continue;
            };
            draw.cubes.push(CubeInstance {
                centre_m: joint.position_m.to_array(),
                half_size_m: 0.03,
                color: fade(color, slot.visibility),
            });
        }
        for (parent, child) in JointId::bones() {
            let a = joints[parent.index()];
            let b = joints[child.index()];
            // A bone is as sure as its less sure end; bones to unseen joints are not drawn.
            let state = if a.state == TrackingState::Tracked {
                b.state
            } else if a.state == TrackingState::Inferred && b.state != TrackingState::NotTracked {
                TrackingState::Inferred
            } else {
                TrackingState::NotTracked
            };
            let Some(color) = state_color(state) else {
                continue;
            };
            let color = fade(color, slot.visibility);
            for end in [a, b] {
                draw.lines.push(LineVertex {
                    position_m: end.position_m.to_array(),
                    _pad: 0.0,
                    color,
                });
            }
        }
        let head = joints[JointId::Head.index()];
        if head.state != TrackingState::NotTracked {
            draw.labels.push(SlotLabel {
                slot_index: slot.index,
                anchor_m: head.position_m + Vec3::new(0.0, 0.28, 0.0),
                opacity: slot.visibility,
            });
        }
    }
    draw
}

/// A floor grid over the tracked area: 1 m squares from 5 m upstage to 1 m downstage.
pub fn floor_grid() -> Vec<LineVertex> {
    let color = [FLOOR_COLOR[0], FLOOR_COLOR[1], FLOOR_COLOR[2], 1.0];
    let vertex = |x: f32, z: f32| LineVertex {
        position_m: [x, 0.0, z],
        _pad: 0.0,
        color,
    };
    let mut lines = Vec::new();
    for i in -3..=3 {
        let x = i as f32;
        lines.extend([vertex(x, 1.0), vertex(x, -5.0)]);
    }
    for i in -5..=1 {
        let z = i as f32;
        lines.extend([vertex(-3.0, z), vertex(3.0, z)]);
    }
    lines
}

/// The unit cube's triangles: position and outward normal per vertex (36 vertices).
pub fn unit_cube() -> Vec<[f32; 6]> {
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    let mut vertices = Vec::with_capacity(36);
    for (n, u, v) in faces {
        let n = Vec3::from(n);
        let u = Vec3::from(u);
        let v = Vec3::from(v);
        let corner = |a: f32, b: f32| {
            let p = n + u * a + v * b;
            [p.x, p.y, p.z, n.x, n.y, n.z]
        };
        // Counter-clockwise seen from outside (u × v = n).
        vertices.extend([
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ]);
    }
    vertices
}

#[cfg(test)]
mod tests {
    use shared::{SlotFrame, SlotState, StageJoint};

    use super::*;

    fn frame_with_one_body(state_of: impl Fn(JointId) -> TrackingState) -> StageFrame {
        let mut frame = StageFrame::empty(1);
        let mut joints = [StageJoint::default(); JointId::COUNT];
        for joint in JointId::ALL {
            joints[joint.index()] = StageJoint {
                position_m: Vec3::new(0.0, 1.0 + joint.index() as f32 * 0.01, -2.0),
                state: state_of(joint),
            };
        }
        frame.slots[3] = SlotFrame {
            index: 3,
            state: SlotState::Tracked,
            visibility: 1.0,
            tracking_id: Some(9),
            performer: Some(1),
            joints: Some(joints),
            pose: None,
        };
        frame
    }

    #[test]
    fn a_tracked_body_gives_a_cube_per_joint_a_line_per_bone_and_a_label() {
        let draw = skeleton_scene(&frame_with_one_body(|_| TrackingState::Tracked));
        assert_eq!(draw.cubes.len(), 25);
        assert_eq!(draw.lines.len(), 24 * 2);
        assert_eq!(draw.labels.len(), 1);
        assert_eq!(draw.labels[0].slot_index, 3);
        assert!(draw.cubes.iter().all(|c| c.color[..3] == TRACKED_COLOR));
    }

    #[test]
    fn colours_follow_the_tracking_state() {
        let draw = skeleton_scene(&frame_with_one_body(|joint| match joint {
            JointId::HandLeft => TrackingState::Inferred,
            JointId::HandTipLeft => TrackingState::NotTracked,
            _ => TrackingState::Tracked,
        }));
        assert_eq!(draw.cubes.len(), 24, "the unseen joint has no cube");
        assert_eq!(draw.lines.len(), 23 * 2, "nor a bone");
        let yellow = draw
            .cubes
            .iter()
            .filter(|c| c.color[..3] == INFERRED_COLOR)
            .count();
        assert_eq!(yellow, 1);
        // Wrist → hand is inferred: yellow.
        let yellow_lines = draw
            .lines
            .iter()
            .filter(|v| v.color[..3] == INFERRED_COLOR)
            .count();
        assert_eq!(yellow_lines, 2);
    }

    #[test]
    fn hidden_and_empty_slots_draw_nothing() {
        let mut frame = frame_with_one_body(|_| TrackingState::Tracked);
        frame.slots[3].visibility = 0.0;
        assert_eq!(skeleton_scene(&frame), SceneDraw::default());
        assert_eq!(skeleton_scene(&StageFrame::empty(0)), SceneDraw::default());
    }

    #[test]
    fn the_cube_is_closed_and_faces_outward() {
        let cube = unit_cube();
        assert_eq!(cube.len(), 36);
        for tri in cube.chunks(3) {
            let p = |i: usize| Vec3::new(tri[i][0], tri[i][1], tri[i][2]);
            let n = Vec3::new(tri[0][3], tri[0][4], tri[0][5]);
            let face_normal = (p(1) - p(0)).cross(p(2) - p(0));
            assert!(face_normal.dot(n) > 0.0, "clockwise triangle {tri:?}");
        }
    }
}
