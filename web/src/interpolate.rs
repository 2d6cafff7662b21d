//! Drawing at the display's rate from 30 Hz frames: the stage shows the moment one frame period
//! ago, blended between the two frames around it (positions lerped, rotations slerped), so a
//! 60 Hz projector sees motion every refresh instead of each pose twice. A slot whose performer
//! changed between the two frames is not blended.

use shared::StageFrame;

/// How far behind the newest frame the stage draws: one sensor frame, milliseconds.
pub const DELAY_MS: f64 = 1000.0 / 30.0;

/// The two newest frames and when they arrived.
#[derive(Clone, Debug, Default)]
pub struct FrameHistory {
    previous: Option<(StageFrame, f64)>,
    latest: Option<(StageFrame, f64)>,
}

impl FrameHistory {
    /// A frame arrived at `arrival_ms`.
    pub fn push(&mut self, frame: StageFrame, arrival_ms: f64) {
        self.previous = self.latest.take();
        self.latest = Some((frame, arrival_ms));
    }

    /// The newest frame as it arrived.
    pub fn latest(&self) -> Option<&StageFrame> {
        self.latest.as_ref().map(|(frame, _)| frame)
    }

    /// The frame to draw at `now_ms`.
    pub fn sample(&self, now_ms: f64) -> Option<StageFrame> {
        let (latest, t1) = self.latest.as_ref()?;
        let Some((previous, t0)) = self.previous.as_ref() else {
            return Some(latest.clone());
        };
        let span = (t1 - t0).max(1.0);
        let alpha = (((now_ms - DELAY_MS) - t0) / span).clamp(0.0, 1.0) as f32;
        Some(blend(previous, latest, alpha))
    }
}

/// `latest` with every slot that holds the same performer in both frames moved `alpha` of the
/// way from `previous`.
pub fn blend(previous: &StageFrame, latest: &StageFrame, alpha: f32) -> StageFrame {
    let mut out = latest.clone();
    for (slot, before) in out.slots.iter_mut().zip(&previous.slots) {
        if slot.tracking_id.is_none() || slot.tracking_id != before.tracking_id {
            continue;
        }
        slot.visibility = before.visibility + (slot.visibility - before.visibility) * alpha;
        if let (Some(joints), Some(old)) = (slot.joints.as_mut(), before.joints.as_ref()) {
            for (joint, old) in joints.iter_mut().zip(old) {
                joint.position_m = old.position_m.lerp(joint.position_m, alpha);
            }
        }
        if let (Some(pose), Some(old)) = (slot.pose.as_mut(), before.pose.as_ref()) {
            pose.hips_position_m = old.hips_position_m.lerp(pose.hips_position_m, alpha);
            for (q, old) in pose.bone_rotations.iter_mut().zip(&old.bone_rotations) {
                *q = old.slerp(*q, alpha).normalize();
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};
    use shared::humanoid::HumanoidPose;
    use shared::{JointId, SlotFrame, SlotState, StageJoint, TrackingState};

    use super::*;

    fn frame(seq: u64, id: u64, x: f32, angle: f32) -> StageFrame {
        let mut frame = StageFrame::empty(seq);
        let mut pose = HumanoidPose::rest(Vec3::new(x, 0.9, -2.0));
        pose.bone_rotations[3] = Quat::from_rotation_y(angle);
        frame.slots[0] = SlotFrame {
            index: 0,
            state: SlotState::Tracked,
            visibility: 1.0,
            tracking_id: Some(id),
            joints: Some(
                [StageJoint {
                    position_m: Vec3::new(x, 1.0, -2.0),
                    state: TrackingState::Tracked,
                }; JointId::COUNT],
            ),
            pose: Some(pose),
        };
        frame
    }

    #[test]
    fn halfway_between_two_frames_is_halfway() {
        let mut history = FrameHistory::default();
        history.push(frame(1, 7, 0.0, 0.0), 1000.0);
        history.push(frame(2, 7, 1.0, 1.0), 1033.3);
        // Drawn one frame late: half a period after the newest arrived is the middle.
        let mid = history.sample(1033.3 + DELAY_MS / 2.0).unwrap();
        let slot = &mid.slots[0];
        let x = slot.joint(JointId::Head).unwrap().position_m.x;
        assert!((x - 0.5).abs() < 0.02, "{x}");
        let pose = slot.pose.unwrap();
        assert!((pose.hips_position_m.x - 0.5).abs() < 0.02);
        let angle = pose.bone_rotations[3].angle_between(Quat::IDENTITY);
        assert!((angle - 0.5).abs() < 0.02, "{angle}");
        // Long after, the newest frame as it is; right away, the previous one.
        assert_eq!(history.sample(5000.0).unwrap(), frame(2, 7, 1.0, 1.0));
        let early = history.sample(1033.3).unwrap();
        assert!(early.slots[0].joint(JointId::Head).unwrap().position_m.x < 0.01);
    }

    #[test]
    fn a_new_performer_in_the_slot_is_not_blended_with_the_old() {
        let mut history = FrameHistory::default();
        history.push(frame(1, 7, 0.0, 0.0), 1000.0);
        history.push(frame(2, 8, 1.0, 1.0), 1033.3);
        let mid = history.sample(1033.3 + DELAY_MS / 2.0).unwrap();
        assert_eq!(mid, frame(2, 8, 1.0, 1.0));
    }
}
