//! Arm twist against the sensor's own bone orientations: the whole pipeline over a real Kinect v2
//! recording, and each posed upper and lower arm's roll compared with the roll the Kinect
//! reports for that bone. The forearm's roll is the sensor's Z axis (it follows the thumb); the
//! upper arm's is its fold direction, a quarter turn from the sensor's Z (see `crate::pose`).

use glam::{Quat, Vec3};
use shared::TrackingState;
use shared::humanoid::HumanoidBone;

use crate::pipeline::Pipeline;
use crate::source::RawFrame;

/// Below this length (the sine of the angle to the bone) an axis says nothing about roll.
const MIN_SIN: f32 = 0.26;
/// Frames after a sensor reversal counted as near it.
pub const REVERSAL_FRAMES: u32 = 10;

/// Twist figures for one bone.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TwistFigures {
    /// Frames compared.
    pub frames: u32,
    /// Mean angle about the bone between the posed roll and the sensor's, degrees.
    pub mean_deg: f32,
    /// Worst such angle away from the sensor's reversals (from [`REVERSAL_FRAMES`] after one),
    /// degrees.
    pub worst_deg: f32,
    /// Worst angle within [`REVERSAL_FRAMES`] of a reversal: the pose ignores a short one and
    /// turns over a lasting one in steps, so it is half a turn out for a moment, degrees.
    pub worst_near_reversal_deg: f32,
    /// Frames whose posed roll turned by more than 90° since the frame before: a flip.
    pub flips: u32,
    /// Frames whose sensor roll turned by more than 90° since the frame before: the sensor's
    /// own flips, which the pose must not follow (the error is measured up to them).
    pub sensor_flips: u32,
}

/// The four arm bones, in the order [`twist`] reports them.
pub const ARM_BONES: [HumanoidBone; 4] = [
    HumanoidBone::LeftUpperArm,
    HumanoidBone::RightUpperArm,
    HumanoidBone::LeftLowerArm,
    HumanoidBone::RightLowerArm,
];

fn across(v: Vec3, axis: Vec3) -> Option<Vec3> {
    let v = v.try_normalize()?;
    let p = v - axis * axis.dot(v);
    (p.length() > MIN_SIN).then(|| p.normalize_or_zero())
}

/// Runs `frames` through the pipeline and compares slot 1's arm twist with the sensor's.
pub fn twist(frames: &[RawFrame]) -> [TwistFigures; 4] {
    let mut pipeline = Pipeline::default();
    let mut sums = [(0.0f64, 0u32, 0.0f32, 0u32); 4];
    let mut sensor_flips = [0u32; 4];
    let mut since_reversal = [u32::MAX; 4];
    let mut worst_near = [0.0f32; 4];
    let mut last_roll: [Option<Vec3>; 4] = [None; 4];
    let mut last_sensor: [Option<Vec3>; 4] = [None; 4];
    for raw in frames {
        let frame = pipeline.process(raw, raw.sensor_time_micros);
        let slot = &frame.slots[0];
        let (Some(pose), Some(id)) = (slot.pose, slot.tracking_id) else {
            last_roll = [None; 4];
            last_sensor = [None; 4];
            continue;
        };
        let Some(body) = raw.bodies.iter().find(|b| b.tracking_id == id) else {
            continue;
        };
        let sensor = pipeline.stage_from_sensor().transform_body(body);
        for (k, bone) in ARM_BONES.into_iter().enumerate() {
            let world: Quat = pose.bone_rotations[bone.index()];
            let direction = world * bone.rest_direction();
            let Some(posed) = across(world * Vec3::Z, direction) else {
                continue;
            };
            if let Some(last) = last_roll[k]
                && posed.angle_between(last) > std::f32::consts::FRAC_PI_2
            {
                sums[k].3 += 1;
            }
            last_roll[k] = Some(posed);
            let (_, tail) = bone.kinect_joints();
            let joint = sensor[tail.index()];
            let Some(orientation) = joint
                .orientation
                .filter(|_| joint.state == TrackingState::Tracked)
            else {
                continue;
            };
            let Some(z) = across(orientation * Vec3::Z, direction) else {
                continue;
            };
            let expected = match bone {
                HumanoidBone::LeftUpperArm => direction.cross(z),
                HumanoidBone::RightUpperArm => z.cross(direction),
                _ => z,
            };
            if let Some(last) = last_sensor[k]
                && expected.angle_between(last) > std::f32::consts::FRAC_PI_2
            {
                sensor_flips[k] += 1;
                since_reversal[k] = 0;
            }
            since_reversal[k] = since_reversal[k].saturating_add(1);
            last_sensor[k] = Some(expected);
            // Up to the sensor's half turns: a reversed axis is the same roll, reported flipped.
            let error = posed
                .angle_between(expected)
                .min(posed.angle_between(-expected))
                .to_degrees();
            let sum = &mut sums[k];
            sum.0 += f64::from(error);
            sum.1 += 1;
            if since_reversal[k] <= REVERSAL_FRAMES {
                worst_near[k] = worst_near[k].max(error);
            } else {
                sum.2 = sum.2.max(error);
            }
        }
    }
    std::array::from_fn(|k| {
        let (total, frames, worst, flips) = sums[k];
        TwistFigures {
            frames,
            mean_deg: (total / f64::from(frames.max(1))) as f32,
            worst_deg: worst,
            worst_near_reversal_deg: worst_near[k],
            flips,
            sensor_flips: sensor_flips[k],
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arm_twist_follows_the_kinects_own_orientations_on_the_real_take() {
        let Some(path) =
            crate::take::import::shared_data("skeletons/kinectron/recorded_skeleton.json")
        else {
            return;
        };
        let frames = crate::take::load_any(&path).expect("the Kinectron take reads");
        let figures = twist(&frames);
        for (bone, f) in ARM_BONES.iter().zip(&figures) {
            eprintln!(
                "{:?}: {} frames, mean {:.1}°, worst {:.1}° ({:.1}° near the sensor's {} reversals), {} flips",
                bone,
                f.frames,
                f.mean_deg,
                f.worst_deg,
                f.worst_near_reversal_deg,
                f.sensor_flips,
                f.flips
            );
            assert!(f.frames > 200, "{bone:?}: {f:?}");
            assert_eq!(f.flips, 0, "{bone:?}: {f:?}");
            // The forearm takes the sensor's roll (but not its reversals); the upper arm its
            // elbow's bend plane where the arm is bent, which the sensor's axis agrees with
            // within a few degrees.
            let forearm = matches!(
                bone,
                HumanoidBone::LeftLowerArm | HumanoidBone::RightLowerArm
            );
            let (mean, worst) = if forearm { (3.0, 3.0) } else { (4.0, 25.0) };
            assert!(f.mean_deg < mean && f.worst_deg < worst, "{bone:?}: {f:?}");
        }
    }
}
