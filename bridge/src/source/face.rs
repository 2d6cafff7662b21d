//! Where a face looks, from points on the head that trackers without a face tracker give
//! (Azure Kinect body tracking, BlazePose): the ears, the eyes and the nose, in Kinect v2
//! camera space. Pure.

use glam::{Mat3, Quat, Vec3};

/// The face's rotation in the Kinect face tracker's convention (identity is a face looking
/// straight at the sensor, upright), from the ears (left–right) and the nose (forward); the
/// eyes, when given, steady both. `None` when the points make no face.
pub fn from_points(
    ear_left: Vec3,
    ear_right: Vec3,
    nose: Vec3,
    eyes: Option<(Vec3, Vec3)>,
) -> Option<Quat> {
    let across = match eyes {
        Some((eye_left, eye_right)) => (ear_left - ear_right) + (eye_left - eye_right),
        None => ear_left - ear_right,
    };
    let left = across.try_normalize()?;
    let ear_middle = (ear_left + ear_right) * 0.5;
    // The nose tip sits below the ears and the eyes above them: between the two is level when
    // the head is upright.
    let front = eyes.map_or(nose, |(l, r)| ((l + r) * 0.5 + nose) * 0.5);
    let ahead = front - ear_middle;
    let forward = (ahead - left * ahead.dot(left)).try_normalize()?;
    let up = forward.cross(left);
    // At rest (facing the sensor, upright) the face's left is the sensor's −X, up +Y, and it
    // looks along −Z: the rotation takes those axes to the ones seen.
    let seen_axes = Mat3::from_cols(left, up, forward);
    let rest_axes = Mat3::from_cols(Vec3::NEG_X, Vec3::Y, Vec3::NEG_Z);
    let rotation = Quat::from_mat3(&(seen_axes * rest_axes.transpose())).normalize();
    rotation.is_finite().then_some(rotation)
}
