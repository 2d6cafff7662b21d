//! Azure Kinect Body Tracking `offline_processor` JSON:
//! `frames[].{timestamp_usec, bodies[].{body_id, joint_positions (32 × [x, y, z] mm),
//! joint_orientations (32 × [w, x, y, z])}}`, in the depth camera's frame (+X right, +Y down,
//! +Z forward). Mapped onto the Kinect v2's 25 joints and camera space (+X the sensor's left,
//! +Y up, metres): a half turn about Z. Orientations are not carried over: their per-joint axes
//! are undocumented (sensor brief §2.3), and the pose is solved from positions.

use glam::Vec3;
use serde::Deserialize;

use crate::source::RawFrame;
use crate::source::k4abt::convert::{K4ABT_JOINTS, K4abtJoint, body_from_k4abt};
use crate::take::TakeError;

#[derive(Deserialize)]
struct File {
    frames: Vec<Frame>,
}

#[derive(Deserialize)]
struct Frame {
    timestamp_usec: u64,
    #[serde(default)]
    bodies: Vec<Body>,
}

#[derive(Deserialize)]
struct Body {
    body_id: u64,
    joint_positions: Vec<[f32; 3]>,
}

/// Parses an offline_processor file.
pub fn parse(text: &str) -> Result<Vec<RawFrame>, TakeError> {
    let file: File = serde_json::from_str(text).map_err(|err| TakeError::Malformed {
        format: "Azure Kinect offline_processor JSON",
        line: err.line(),
        reason: format!("column {}: {err}", err.column()),
    })?;
    let mut frames = Vec::with_capacity(file.frames.len());
    for (index, frame) in file.frames.into_iter().enumerate() {
        let mut bodies = Vec::with_capacity(frame.bodies.len());
        for body in frame.bodies {
            if body.joint_positions.len() != K4ABT_JOINTS {
                return Err(TakeError::Malformed {
                    format: "Azure Kinect offline_processor JSON",
                    line: 1,
                    reason: format!(
                        "frame {index}: body {} has {} joints, not 32",
                        body.body_id,
                        body.joint_positions.len()
                    ),
                });
            }
            // The file has no confidences: every joint was seen.
            let mut joints = [K4abtJoint::default(); K4ABT_JOINTS];
            for (joint, [x, y, z]) in joints.iter_mut().zip(&body.joint_positions) {
                *joint = K4abtJoint {
                    position_mm: Vec3::new(*x, *y, *z),
                    confidence: 2,
                };
            }
            bodies.push(body_from_k4abt(body.body_id, &joints));
        }
        frames.push(RawFrame {
            sensor_time_micros: frame.timestamp_usec,
            bodies,
            floor_plane: None,
        });
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snippet(joints: usize) -> String {
        let positions: Vec<String> = (0..joints)
            .map(|i| format!("[{}, {}, 2000.0]", i as f32 * 10.0, -(i as f32) * 20.0))
            .collect();
        let orientations = vec!["[1.0, 0.0, 0.0, 0.0]"; joints].join(", ");
        format!(
            r#"{{
    "k4abt_sdk_version": "1.1.2",
    "frames": [
        {{ "bodies": [ {{ "body_id": 3, "joint_orientations": [{orientations}],
                          "joint_positions": [{}] }} ],
           "frame_id": 0, "num_bodies": 1, "timestamp_usec": 1000 }},
        {{ "bodies": [], "frame_id": 2, "num_bodies": 0, "timestamp_usec": 67667 }}
    ]
}}"#,
            positions.join(", ")
        )
    }

    #[test]
    fn a_snippet_imports_in_kinect_v2_space() {
        use shared::JointId;
        let frames = parse(&snippet(32)).unwrap();
        assert_eq!(frames.len(), 2);
        let body = &frames[0].bodies[0];
        assert_eq!(body.tracking_id, 3);
        // HEAD (26) was at (260, -520, 2000) mm: x and y flip, metres.
        let head = body.joints[JointId::Head.index()].position_m;
        assert!(head.distance(Vec3::new(-0.26, 0.52, 2.0)) < 1e-6, "{head}");
        assert!(frames[1].bodies.is_empty());
    }

    #[test]
    fn broken_files_are_refused_with_a_place() {
        let err = parse(&snippet(31)).unwrap_err().to_string();
        assert!(err.contains("31 joints, not 32"), "{err}");
        let err = parse("{\n\"frames\": [ {\"timestamp_usec\": \"soon\"} ]\n}")
            .unwrap_err()
            .to_string();
        assert!(err.contains("offline_processor JSON, line 2"), "{err}");
    }
}
