//! Calibrate: `stage_from_sensor`, from the floor plane the sensor reports (tilt and height
//! removed) or a fixed sensor height, plus the operator's yaw, offset and mirror.

use std::f32::consts::PI;

use glam::{Quat, Vec3, Vec4};
use shared::JointId;
use shared::protocol::SensorPlacement;
use shared::show::CalibrationSettings;

use crate::source::{RawBody, RawJoint};

/// The operator's calibration settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Level the scene with the sensor's floor plane when it reports one.
    pub use_floor_plane: bool,
    /// Sensor height above the floor, used when the sensor gives no floor plane, metres.
    pub sensor_height_m: f32,
    /// Turn of the whole scene about +Y after levelling, radians.
    pub yaw_rad: f32,
    /// Shift of the whole scene after turning, metres in stage space.
    pub offset_m: Vec3,
    /// Show the performers as in a mirror (left and right swapped).
    pub mirror: bool,
}

impl Default for Calibration {
    fn default() -> Self {
        Self {
            use_floor_plane: true,
            sensor_height_m: 1.0,
            yaw_rad: 0.0,
            offset_m: Vec3::ZERO,
            mirror: false,
        }
    }
}

impl From<&CalibrationSettings> for Calibration {
    fn from(settings: &CalibrationSettings) -> Self {
        Self {
            use_floor_plane: settings.use_floor_plane,
            sensor_height_m: settings.sensor_height_m,
            yaw_rad: settings.yaw_deg.to_radians(),
            offset_m: Vec3::from_array(settings.offset_m),
            mirror: settings.mirror,
        }
    }
}

/// The rigid transform from sensor camera space to stage space, with an optional mirror.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageFromSensor {
    rotation: Quat,
    translation: Vec3,
    mirror: bool,
}

impl StageFromSensor {
    /// Builds the transform for a frame. A floor plane is used when it looks like one (a unit
    /// normal pointing roughly up, a finite height); otherwise the fixed height, no tilt.
    pub fn new(floor_plane: Option<Vec4>, calibration: &Calibration) -> Self {
        let floor_plane = floor_plane.filter(|_| calibration.use_floor_plane);
        let (level, height_m) = match floor_plane.and_then(usable_floor) {
            Some((normal, height_m)) => (Quat::from_rotation_arc(normal, Vec3::Y), height_m),
            None => (Quat::IDENTITY, calibration.sensor_height_m),
        };
        // The sensor looks upstage: its +Z is the stage's −Z and its +X (its own left) is the
        // stage's −X. That is a half turn about Y, not a mirror.
        let rotation =
            Quat::from_rotation_y(calibration.yaw_rad) * Quat::from_rotation_y(PI) * level;
        Self {
            rotation,
            translation: Vec3::new(0.0, height_m, 0.0) + calibration.offset_m,
            mirror: calibration.mirror,
        }
    }

    /// The turn from sensor space to stage space (before any mirror).
    pub fn rotation(&self) -> Quat {
        self.rotation
    }

    /// Maps a point from sensor space to stage space.
    pub fn transform_point(&self, point_in_sensor: Vec3) -> Vec3 {
        let point_in_stage = self.rotation * point_in_sensor + self.translation;
        if self.mirror {
            point_in_stage * Vec3::new(-1.0, 1.0, 1.0)
        } else {
            point_in_stage
        }
    }

    /// Maps a whole body; in mirror mode left and right joints also swap roles, so the mirrored
    /// body is a proper body again (its left arm is on its left).
    pub fn transform_body(&self, body: &RawBody) -> [RawJoint; JointId::COUNT] {
        let mut out = body.joints;
        for joint in JointId::ALL {
            let source = if self.mirror { joint.mirrored() } else { joint };
            let raw = body.joints[source.index()];
            out[joint.index()] = RawJoint {
                position_m: self.transform_point(raw.position_m),
                // A mirror image of a rotation is no rotation: in mirror mode the pose comes
                // from positions alone.
                orientation: raw
                    .orientation
                    .filter(|_| !self.mirror)
                    .map(|q| (self.rotation * q).normalize()),
                state: raw.state,
            };
        }
        out
    }
}

impl StageFromSensor {
    /// Where a face looks, in stage space, as the head's world rotation: identity is the
    /// normalized T-pose's head, facing the audience. The sensor's face rotation is identity for
    /// a face looking at the sensor, which faces the audience from the front of the stage. In
    /// mirror mode `None`: a mirror image of a rotation is no rotation (the head follows the
    /// neck).
    pub fn transform_face(&self, face_in_sensor: Option<Quat>) -> Option<Quat> {
        if self.mirror {
            return None;
        }
        // A face looking at the sensor: its rotation in the sensor is identity, in the stage the
        // sensor's own turn; a normalized head facing +Z is identity.
        let facing_sensor = Quat::from_rotation_y(PI);
        face_in_sensor
            .map(|face| (self.rotation * face * facing_sensor.inverse()).normalize())
            .filter(|q| q.is_finite())
    }

    /// The body's hands, left then right, as the stage sees them: swapped in mirror mode.
    pub fn transform_hands(&self, hands: [shared::Hand; 2]) -> [shared::Hand; 2] {
        if self.mirror {
            [hands[1], hands[0]]
        } else {
            hands
        }
    }
}

/// The sensor's height, tilt and roll from a floor plane in its camera space (the Kinect SDK's
/// `FloorClipPlane`: unit normal up from the floor, distance from the sensor).
pub fn sensor_placement(floor_plane: Vec4) -> Option<SensorPlacement> {
    let (normal, height_m) = usable_floor(floor_plane)?;
    Some(SensorPlacement {
        height_m,
        // A sensor looking down sees "up" lean back toward it (−Z): its forward axis points
        // below level, so up is partly behind it.
        tilt_deg: (-normal.z).atan2(normal.y).to_degrees(),
        roll_deg: (-normal.x).atan2(normal.y).to_degrees(),
    })
}

fn usable_floor(plane: Vec4) -> Option<(Vec3, f32)> {
    let normal = plane.truncate();
    let length = normal.length();
    let looks_like_a_floor = (0.9..1.1).contains(&length)
        && normal.y / length > 0.5
        && plane.w.is_finite()
        && (0.0..10.0).contains(&plane.w);
    looks_like_a_floor.then(|| (normal / length, plane.w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::{DEMO_MOUNT, DemoScene, SensorMount};

    #[test]
    fn the_floor_plane_undoes_the_sensor_tilt_and_height() {
        let mount = SensorMount {
            height_m: 1.3,
            pitch_down_rad: 12f32.to_radians(),
        };
        let transform =
            StageFromSensor::new(Some(mount.floor_plane_in_camera()), &Calibration::default());
        for point_in_stage in [Vec3::new(0.5, 0.0, -2.0), Vec3::new(-1.2, 1.7, -4.0)] {
            let back = transform.transform_point(mount.camera_from_stage(point_in_stage));
            assert!(
                back.distance(point_in_stage) < 1e-5,
                "{back} vs {point_in_stage}"
            );
        }
    }

    #[test]
    fn the_floor_plane_gives_the_sensors_height_and_tilt() {
        // Looking 10° down: up, in the sensor's axes, leans back toward it.
        let tilt = 10f32.to_radians();
        let plane = Vec4::new(0.0, tilt.cos(), -tilt.sin(), 1.25);
        let placement = sensor_placement(plane).expect("a floor");
        assert!((placement.height_m - 1.25).abs() < 1e-6);
        assert!((placement.tilt_deg - 10.0).abs() < 1e-3, "{placement:?}");
        assert!(placement.roll_deg.abs() < 1e-3);
        // The same from the camera source's floor, made from a mount tilted 12° down (an
        // independent derivation: a rotation of the lens, not of the normal).
        let mount = shared::camera::CameraMount {
            height_m: 1.1,
            tilt_down_deg: 12.0,
            vertical_fov_deg: 50.0,
        };
        let placement = sensor_placement(crate::source::camera::placement::floor_plane(&mount))
            .expect("a floor");
        assert!((placement.tilt_deg - 12.0).abs() < 1e-3, "{placement:?}");
        assert_eq!(sensor_placement(Vec4::ZERO), None, "no floor found");
    }

    #[test]
    fn without_a_floor_plane_the_fixed_height_is_used() {
        let calibration = Calibration {
            sensor_height_m: 0.8,
            ..Calibration::default()
        };
        let transform = StageFromSensor::new(None, &calibration);
        // A point 2 m in front of the sensor at its own height: upstage, 0.8 m up.
        let p = transform.transform_point(Vec3::new(0.0, 0.0, 2.0));
        assert!(p.distance(Vec3::new(0.0, 0.8, -2.0)) < 1e-6, "{p}");
        // The operator may also ignore a floor plane the sensor gives (a raked stage, a
        // reflective floor): the same fixed height then.
        let ignoring = Calibration {
            use_floor_plane: false,
            ..calibration
        };
        let tilted_floor = Some(Vec4::new(0.0, 0.96, 0.28, 1.4));
        let transform = StageFromSensor::new(tilted_floor, &ignoring);
        let p = transform.transform_point(Vec3::new(0.0, 0.0, 2.0));
        assert!(p.distance(Vec3::new(0.0, 0.8, -2.0)) < 1e-6, "{p}");
        // The sensor's left (+X) is the stage's −X: a half turn, not a mirror.
        let p = transform.transform_point(Vec3::new(1.0, 0.0, 2.0));
        assert!(p.distance(Vec3::new(-1.0, 0.8, -2.0)) < 1e-6, "{p}");
        // A broken plane (zero, as a Kinect sends before it finds the floor) is ignored too.
        assert_eq!(
            StageFromSensor::new(Some(Vec4::ZERO), &calibration),
            transform
        );
    }

    #[test]
    fn demo_bodies_come_back_to_their_true_stage_positions() {
        let scene = DemoScene::new(3);
        let (mut close, mut total) = (0, 0);
        for frame_index in (0..1800).step_by(13) {
            let raw = scene.frame_at(frame_index);
            let truth = scene.truth_at(frame_index);
            let transform = StageFromSensor::new(raw.floor_plane, &Calibration::default());
            for (body, truth) in raw.bodies.iter().zip(truth) {
                assert_eq!(body.tracking_id, truth.tracking_id);
                let joints = transform.transform_body(body);
                for (joint, true_position) in joints.iter().zip(truth.joints_in_stage) {
                    if joint.state == shared::TrackingState::Tracked {
                        total += 1;
                        // Only the demo's 4 mm noise should remain (a 2 cm ball is 5 sigma in
                        // 3D); seen from behind, left and right are swapped on purpose.
                        close += usize::from(joint.position_m.distance(true_position) < 0.02);
                    }
                }
            }
        }
        assert!(
            close as f32 > 0.9 * total as f32,
            "{close} of {total} joints close"
        );
        assert_eq!(DEMO_MOUNT.height_m, 0.9);
    }

    #[test]
    fn yaw_offset_and_mirror_apply_in_stage_space() {
        let calibration = Calibration {
            use_floor_plane: true,
            sensor_height_m: 1.0,
            yaw_rad: PI / 2.0,
            offset_m: Vec3::new(0.0, 0.0, 1.0),
            mirror: true,
        };
        let transform = StageFromSensor::new(None, &calibration);
        // 2 m in front of the sensor → (0, 1, −2) → turned a quarter → (−2, 1, 0) → shifted
        // (−2, 1, 1) → mirrored (2, 1, 1).
        let p = transform.transform_point(Vec3::new(0.0, 0.0, 2.0));
        assert!(p.distance(Vec3::new(2.0, 1.0, 1.0)) < 1e-5, "{p}");
    }
}
