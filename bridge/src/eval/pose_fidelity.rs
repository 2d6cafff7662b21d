//! How faithfully the pipeline poses performers: every solved bone against the filtered bone it
//! was solved from, over real recordings and the demo.

use shared::humanoid::{HumanoidBone, HumanoidPose};
use shared::{JointId, StageJoint, TrackingState};

/// The angle between a posed bone's direction and the observed bone, degrees; `None` when the
/// bone's ends were not both seen.
pub fn bone_direction_error_deg(
    pose: &HumanoidPose,
    joints: &[StageJoint; JointId::COUNT],
    bone: HumanoidBone,
) -> Option<f32> {
    let (head, tail) = bone.kinect_joints();
    let (a, b) = (joints[head.index()], joints[tail.index()]);
    if a.state == TrackingState::NotTracked || b.state == TrackingState::NotTracked {
        return None;
    }
    let observed = (b.position_m - a.position_m).try_normalize()?;
    let posed = pose.bone_rotations[bone.index()] * bone.rest_direction();
    Some(posed.angle_between(observed).to_degrees())
}

/// Pose fidelity over a recording: run the pipeline and compare every solved bone with the
/// filtered bone it was solved from.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fidelity {
    /// Bone-frames compared.
    pub samples: u32,
    /// Mean angle between posed and observed bone, degrees.
    pub mean_deg: f32,
    /// Worst angle, degrees.
    pub worst_deg: f32,
    /// Consecutive frames where a bone's quaternion changed sign.
    pub sign_flips: u32,
}

/// Measures [`Fidelity`] of the whole pipeline over `frames` (slot 1 only).
pub fn fidelity(frames: &[crate::source::RawFrame]) -> Fidelity {
    let mut pipeline = crate::pipeline::Pipeline::default();
    let mut total = 0.0f64;
    let mut result = Fidelity::default();
    let mut previous: Option<HumanoidPose> = None;
    for raw in frames {
        let frame = pipeline.process(raw, 0);
        let slot = &frame.slots[0];
        let (Some(pose), Some(joints)) = (slot.pose, slot.joints) else {
            previous = None;
            continue;
        };
        if slot.state != shared::SlotState::Tracked && slot.state != shared::SlotState::Entering {
            continue; // A held pose is not solved from this frame's joints.
        }
        for bone in HumanoidBone::ALL {
            if let Some(error) = bone_direction_error_deg(&pose, &joints, bone) {
                total += f64::from(error);
                result.samples += 1;
                result.worst_deg = result.worst_deg.max(error);
            }
        }
        if let Some(previous) = previous {
            result.sign_flips += pose
                .bone_rotations
                .iter()
                .zip(previous.bone_rotations)
                .filter(|(q, p)| q.dot(*p) < 0.0)
                .count() as u32;
        }
        previous = Some(pose);
    }
    result.mean_deg = (total / f64::from(result.samples.max(1))) as f32;
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_real_kinectron_recording_is_posed_faithfully() {
        let Some(path) =
            crate::take::import::shared_data("skeletons/kinectron/recorded_skeleton.json")
        else {
            return;
        };
        let frames = crate::take::load_any(&path).unwrap();
        let figures = fidelity(&frames);
        eprintln!("Kinectron: {figures:?}");
        assert!(figures.samples > 4000, "{figures:?}");
        assert_eq!(figures.sign_flips, 0);
        assert!(
            figures.mean_deg < 1.0 && figures.worst_deg < 3.0,
            "{figures:?}"
        );
    }

    /// A performer standing as usual has feet at rest, so a rig's feet stand flat as in its
    /// rest pose instead of pointing their toes into the floor: over the real recordings, the
    /// median pitch of the feet below the hips' horizontal is the rest's. (Each recording's own
    /// median lies between 14 and 43 degrees: the sensor's foot joint is not steady enough for
    /// more without a contact model.)
    #[test]
    fn standing_feet_are_at_rest_on_real_recordings() {
        let mut pitches: Vec<f32> = Vec::new();
        for name in [
            "kinectron/recorded_skeleton.json",
            "msr-labanotation/Ges01_wavehand.csv",
            "msr-labanotation/Ges02_balancinghands.csv",
            "msr-labanotation/Ges03_drawlines.csv",
        ] {
            let Some(path) = crate::take::import::shared_data(&format!("skeletons/{name}")) else {
                return;
            };
            let frames = crate::take::load_any(&path).unwrap();
            let mut pipeline = crate::pipeline::Pipeline::default();
            let mut these: Vec<f32> = Vec::new();
            for raw in &frames {
                let frame = pipeline.process(raw, 0);
                let Some(pose) = frame.slots[0].pose else {
                    continue;
                };
                let hips = pose.bone_rotations[HumanoidBone::Hips.index()];
                for foot in [HumanoidBone::LeftFoot, HumanoidBone::RightFoot] {
                    let toes =
                        hips.inverse() * pose.bone_rotations[foot.index()] * foot.rest_direction();
                    these.push((-toes.y).clamp(-1.0, 1.0).asin().to_degrees());
                }
            }
            these.sort_by(f32::total_cmp);
            eprintln!(
                "{name}: feet {:.1} deg below the hips' horizontal (median of {})",
                these[these.len() / 2],
                these.len()
            );
            pitches.extend(these);
        }
        pitches.sort_by(f32::total_cmp);
        let median = pitches[pitches.len() / 2];
        eprintln!("all: {median:.1} deg");
        assert!(pitches.len() > 1000, "{} samples", pitches.len());
        assert!(
            (median - shared::humanoid::FOOT_PITCH_DEG).abs() < 3.0,
            "{median} deg"
        );
    }

    #[test]
    fn the_demo_is_posed_faithfully() {
        let scene = crate::source::demo::DemoScene::new(1);
        let frames: Vec<_> = (0..1800).map(|i| scene.frame_at(i)).collect();
        let figures = fidelity(&frames);
        eprintln!("demo: {figures:?}");
        assert_eq!(figures.sign_flips, 0);
        assert!(
            figures.mean_deg < 1.0 && figures.worst_deg < 3.0,
            "{figures:?}"
        );
    }
}
