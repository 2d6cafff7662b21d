//! Kinectron JSON: an array with one element per body per frame. Tracking ids are strings (they
//! exceed 2^53); timestamps are milliseconds since the start; there are no per-joint tracking
//! states, and leaf joints carry the zero quaternion for "no orientation".

use std::collections::BTreeMap;

use serde::Deserialize;
use shared::JointId;

use crate::source::RawFrame;
use crate::source::kinect2_convert::{
    CameraSpacePoint, SdkBody, SdkJoint, SdkJointOrientation, Vector4, body_from_sdk,
};
use crate::take::TakeError;

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Element {
    tracked: bool,
    tracking_id: String,
    #[serde(default)]
    left_hand_state: i32,
    #[serde(default)]
    right_hand_state: i32,
    joints: Vec<Joint>,
    #[serde(rename = "record_timestamp")]
    record_timestamp: f64,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Joint {
    camera_x: f32,
    camera_y: f32,
    camera_z: f32,
    #[serde(default)]
    orientation_x: f32,
    #[serde(default)]
    orientation_y: f32,
    #[serde(default)]
    orientation_z: f32,
    #[serde(default)]
    orientation_w: f32,
}

/// Parses a Kinectron recording.
pub fn parse(text: &str) -> Result<Vec<RawFrame>, TakeError> {
    let elements: Vec<Element> =
        serde_json::from_str(text).map_err(|err| TakeError::Malformed {
            format: "Kinectron JSON",
            line: err.line(),
            reason: format!("column {}: {err}", err.column()),
        })?;
    // Bodies of one frame share a timestamp.
    let mut frames: BTreeMap<u64, RawFrame> = BTreeMap::new();
    for (index, element) in elements.into_iter().enumerate() {
        let malformed = |reason: String| TakeError::Malformed {
            format: "Kinectron JSON",
            line: 1,
            reason: format!("element {index}: {reason}"),
        };
        if !element.tracked {
            continue;
        }
        let tracking_id: u64 = element.tracking_id.parse().map_err(|_| {
            malformed(format!(
                "tracking id {:?} is not a number",
                element.tracking_id
            ))
        })?;
        if element.joints.len() != JointId::COUNT {
            return Err(malformed(format!(
                "{} joints, not 25",
                element.joints.len()
            )));
        }
        if !(element.record_timestamp.is_finite() && element.record_timestamp >= 0.0) {
            return Err(malformed(format!("timestamp {}", element.record_timestamp)));
        }
        // Kinectron writes the SDK's own values in its order: read them as the Windows source
        // reads the SDK.
        let mut sdk = SdkBody {
            tracking_id,
            joints: [SdkJoint::default(); JointId::COUNT],
            orientations: [SdkJointOrientation::default(); JointId::COUNT],
            hand_left: (element.left_hand_state, 0),
            hand_right: (element.right_hand_state, 0),
            face: None,
        };
        for (index, joint) in element.joints.iter().enumerate() {
            let position = CameraSpacePoint {
                x: joint.camera_x,
                y: joint.camera_y,
                z: joint.camera_z,
            };
            // All zero is the SDK's "not tracked"; otherwise Kinectron does not say.
            let seen = position != CameraSpacePoint::default();
            sdk.joints[index] = SdkJoint {
                joint_type: index as i32,
                position,
                tracking_state: if seen { 2 } else { 0 },
            };
            sdk.orientations[index] = SdkJointOrientation {
                joint_type: index as i32,
                orientation: Vector4 {
                    x: joint.orientation_x,
                    y: joint.orientation_y,
                    z: joint.orientation_z,
                    w: joint.orientation_w,
                },
            };
        }
        let time_micros = (element.record_timestamp * 1000.0) as u64;
        let frame = frames.entry(time_micros).or_insert_with(|| RawFrame {
            sensor_time_micros: time_micros,
            bodies: Vec::new(),
            floor_plane: None,
        });
        if !frame.bodies.iter().any(|b| b.tracking_id == tracking_id) {
            frame.bodies.push(body_from_sdk(&sdk));
        }
    }
    Ok(frames.into_values().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_real_recording_imports() {
        let Some(path) =
            crate::take::import::shared_data("skeletons/kinectron/recorded_skeleton.json")
        else {
            return;
        };
        let frames = crate::take::load_any(&path).unwrap();
        assert!(frames.len() > 250, "{} frames", frames.len());
        assert!(
            frames
                .windows(2)
                .all(|w| w[1].sensor_time_micros > w[0].sensor_time_micros)
        );
        let body = &frames[0].bodies[0];
        assert_eq!(body.tracking_id, 72_057_594_037_928_243);
        // A person 2.2 m in front of the sensor, head above the spine base.
        let base = body.joints[JointId::SpineBase.index()].position_m;
        let head = body.joints[JointId::Head.index()].position_m;
        assert!((1.5..3.0).contains(&base.z) && head.y > base.y + 0.4);
        // Leaf joints have no orientation, the others do.
        assert!(body.joints[JointId::Head.index()].orientation.is_none());
        assert!(
            body.joints[JointId::ElbowLeft.index()]
                .orientation
                .is_some()
        );
    }

    #[test]
    fn snippets_and_broken_ones() {
        let joint = r#"{"cameraX":0.1,"cameraY":0.2,"cameraZ":2.0,"orientationX":0,"orientationY":0,"orientationZ":0,"orientationW":1}"#;
        let joints = vec![joint; 25].join(",");
        let element = |id: &str, t: u32| {
            format!(
                r#"{{"bodyIndex":0,"tracked":true,"trackingId":"{id}","joints":[{joints}],"record_timestamp":{t}}}"#
            )
        };
        let two_bodies = format!(
            "[{},{},{}]",
            element("1", 0),
            element("2", 0),
            element("1", 33)
        );
        let frames = parse(&two_bodies).unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0].bodies.len(), 2);
        assert_eq!(frames[1].sensor_time_micros, 33_000);

        let err = parse("[{\"tracked\": true,").unwrap_err().to_string();
        assert!(err.contains("Kinectron JSON, line 1"), "{err}");
        let err = parse(&format!("[{}]", element("not-a-number", 0)))
            .unwrap_err()
            .to_string();
        assert!(err.contains("tracking id"), "{err}");
        let short = format!(
            r#"[{{"tracked":true,"trackingId":"1","joints":[{joint}],"record_timestamp":0}}]"#
        );
        assert!(
            parse(&short)
                .unwrap_err()
                .to_string()
                .contains("1 joints, not 25")
        );
    }
}
