//! Where a body seen by a camera stands, pure: the camera's height, tilt and field of view
//! ([`CameraMount`], with the picture's shape a [`View`]) turn the picture position of the feet into a point on the floor, in
//! Kinect v2 camera space (+X the camera's left, +Y up, +Z where it looks). BlazePose's world
//! landmarks give the body's shape around its hips, not its distance; the feet on the floor
//! give the distance.

use glam::{Quat, Vec3, Vec4};
use shared::JointId;
use shared::camera::{CameraMount, CameraPose, landmark as lm};

use crate::source::RawJoint;

/// Beyond this the floor is too far for a picture to place a person usefully, metres.
pub const MAX_FLOOR_DISTANCE_M: f32 = 15.0;
/// A foot landmark at least this visible places the body.
pub const FOOT_VISIBILITY: f32 = 0.5;

/// What a camera sees: its mount and its picture's shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// How the camera is mounted.
    pub mount: CameraMount,
    /// The picture's width over its height.
    pub aspect: f32,
}

/// Turns directions in a camera's space into a level frame (the same origin, +Y straight up).
fn level_from_camera(mount: &CameraMount) -> Quat {
    Quat::from_rotation_x(mount.tilt_down_deg.to_radians())
}

/// The floor in the camera's space in the form a Kinect gives it: `(normal, distance)`, a
/// point `p` is `normal·p + distance` above the floor.
pub fn floor_plane(mount: &CameraMount) -> Vec4 {
    let up = level_from_camera(mount).inverse() * Vec3::Y;
    up.extend(mount.height_m)
}

impl View {
    /// Half the picture's width and height at one metre in front of the lens.
    fn half_extent(&self) -> (f32, f32) {
        let half_height = (self.mount.vertical_fov_deg.to_radians() * 0.5).tan();
        (half_height * self.aspect, half_height)
    }

    /// The direction through a picture point (0..1 across and down), camera space, with
    /// `z = 1`.
    pub fn ray(&self, image: [f32; 2]) -> Vec3 {
        let (half_width, half_height) = self.half_extent();
        Vec3::new(
            -(image[0] - 0.5) * 2.0 * half_width,
            -(image[1] - 0.5) * 2.0 * half_height,
            1.0,
        )
    }

    /// Where a camera-space point appears in the picture; `None` behind the lens.
    pub fn project(&self, point: Vec3) -> Option<[f32; 2]> {
        if point.z <= 1e-4 {
            return None;
        }
        let (half_width, half_height) = self.half_extent();
        Some([
            0.5 - point.x / point.z / (2.0 * half_width),
            0.5 - point.y / point.z / (2.0 * half_height),
        ])
    }

    /// The floor point seen at `image`, camera space; `None` at or above the horizon or beyond
    /// [`MAX_FLOOR_DISTANCE_M`].
    pub fn floor_point(&self, image: [f32; 2]) -> Option<Vec3> {
        let ray = self.ray(image);
        let down = -(level_from_camera(&self.mount) * ray).y;
        if down <= 1e-4 {
            return None;
        }
        let point = ray * (self.mount.height_m / down);
        (point.length() <= MAX_FLOOR_DISTANCE_M).then_some(point)
    }
}

/// Moves joints made around the hips (see
/// [`joints_around_hips`](super::landmarks::joints_around_hips)) to where the body stands: its
/// visible foot landmarks onto the floor point under their place in the picture. `None` (the
/// joints unchanged) when no foot is seen well enough or the feet are not on the visible floor.
pub fn place(
    joints: &mut [RawJoint; JointId::COUNT],
    pose: &CameraPose,
    view: &View,
) -> Option<()> {
    let feet: Vec<_> = [
        lm::LEFT_HEEL,
        lm::RIGHT_HEEL,
        lm::LEFT_FOOT_INDEX,
        lm::RIGHT_FOOT_INDEX,
    ]
    .into_iter()
    .filter_map(|i| pose.landmarks.get(i))
    .filter(|mark| mark.visibility >= FOOT_VISIBILITY)
    .collect();
    if feet.is_empty() {
        return None;
    }
    let count = feet.len() as f32;
    let image = feet.iter().fold([0.0, 0.0], |sum, mark| {
        [
            sum[0] + mark.image[0] / count,
            sum[1] + mark.image[1] / count,
        ]
    });
    let around_hips = feet
        .iter()
        .map(|mark| super::landmarks::kinect_axes(mark.world_m))
        .sum::<Vec3>()
        / count;
    let offset = view.floor_point(image)? - around_hips;
    for joint in joints.iter_mut() {
        joint.position_m += offset;
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::camera::landmarks::{joints_around_hips, kinect_axes, tests::t_pose};

    fn laptop(tilt_down_deg: f32) -> View {
        View {
            mount: CameraMount {
                height_m: 1.1,
                tilt_down_deg,
                vertical_fov_deg: 50.0,
            },
            aspect: 16.0 / 9.0,
        }
    }

    /// The T-pose standing upright with the middle of its feet on the floor `distance_m` in
    /// front of the camera and `across_m` to its left, as BlazePose would see it: world
    /// landmarks in the camera's axes (a tilted camera sees an upright person tilted), picture
    /// positions from the mount.
    fn seen_at(view: &View, distance_m: f32, across_m: f32) -> CameraPose {
        let mut pose = t_pose(0.0);
        let camera_from_level = level_from_camera(&view.mount).inverse();
        for mark in &mut pose.landmarks {
            let tilted = camera_from_level * kinect_axes(mark.world_m);
            mark.world_m = [-tilted.x, -tilted.y, tilted.z];
        }
        let feet_around_hips = [
            lm::LEFT_HEEL,
            lm::RIGHT_HEEL,
            lm::LEFT_FOOT_INDEX,
            lm::RIGHT_FOOT_INDEX,
        ]
        .iter()
        .map(|&i| kinect_axes(pose.landmarks[i].world_m))
        .sum::<Vec3>()
            / 4.0;
        let feet = camera_from_level * Vec3::new(across_m, -view.mount.height_m, distance_m);
        let hips = feet - feet_around_hips;
        for mark in &mut pose.landmarks {
            mark.image = view.project(hips + kinect_axes(mark.world_m)).unwrap();
        }
        pose
    }

    fn hips_at(view: &View, pose: &CameraPose) -> Vec3 {
        let (mut joints, _) = joints_around_hips(pose).unwrap();
        place(&mut joints, pose, view).unwrap();
        joints[JointId::SpineBase.index()].position_m
    }

    #[test]
    fn a_person_twice_as_far_lands_twice_as_far() {
        for tilt in [0.0, 12.0] {
            let view = laptop(tilt);
            let near = hips_at(&view, &seen_at(&view, 2.0, 0.3));
            let far = hips_at(&view, &seen_at(&view, 4.0, 0.6));
            // In the level frame: along the floor from the point under the camera. The feet's
            // middle stood at (across, distance); the hips are 5 cm further back than the
            // middle of heels and toes. (The middle of the feet's picture positions is not
            // quite the picture of their middle: millimetres.)
            let level = |p: Vec3| level_from_camera(&view.mount) * p;
            let (near, far) = (level(near), level(far));
            for (hips, distance, across) in [(near, 2.0, 0.3), (far, 4.0, 0.6)] {
                let expected = Vec3::new(across, 0.94 - view.mount.height_m, distance + 0.05);
                assert!(
                    hips.distance(expected) < 0.01 * distance,
                    "{hips} ≠ {expected}"
                );
            }
            let ratio = (far.z - 0.05) / (near.z - 0.05);
            assert!((ratio - 2.0).abs() < 0.01, "{ratio}");
            assert!((far.x / near.x - 2.0).abs() < 0.01, "{near} {far}");
        }
    }

    #[test]
    fn the_floor_plane_holds_the_floor_points_and_the_horizon_places_nothing() {
        let view = laptop(15.0);
        let plane = floor_plane(&view.mount);
        for image in [[0.5, 0.9], [0.1, 0.99], [0.8, 0.7]] {
            let point = view.floor_point(image).unwrap();
            let height = plane.truncate().dot(point) + plane.w;
            assert!(height.abs() < 1e-4, "{image:?}: {height}");
            let back = view.project(point).unwrap();
            assert!((back[0] - image[0]).abs() < 1e-5 && (back[1] - image[1]).abs() < 1e-5);
        }
        // The camera's own height above the floor.
        assert!((plane.w - 1.1).abs() < 1e-6);
        // The calibration reads the plane as a depth sensor's: floor points land on the
        // stage's floor.
        let stage_from_camera = crate::calibrate::StageFromSensor::new(
            Some(plane),
            &crate::calibrate::Calibration::default(),
        );
        for image in [[0.5, 0.9], [0.2, 0.8]] {
            let on_stage = stage_from_camera.transform_point(view.floor_point(image).unwrap());
            assert!(on_stage.y.abs() < 1e-4, "{image:?}: {on_stage}");
        }
        // A level camera sees no floor above the picture's middle.
        assert!(laptop(0.0).floor_point([0.5, 0.4]).is_none());
        // Feet not seen: the body is not placed.
        let mut pose = seen_at(&view, 3.0, 0.0);
        for i in [
            lm::LEFT_HEEL,
            lm::RIGHT_HEEL,
            lm::LEFT_FOOT_INDEX,
            lm::RIGHT_FOOT_INDEX,
        ] {
            pose.landmarks[i].visibility = 0.2;
        }
        let (mut joints, _) = joints_around_hips(&pose).unwrap();
        let before = joints;
        assert!(place(&mut joints, &pose, &view).is_none());
        assert_eq!(joints, before);
    }
}
