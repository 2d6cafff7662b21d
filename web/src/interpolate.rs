//! Drawing at the display's rate from 30 Hz frames, in one of two [`Timing`]s. *Delay* (sessions
//! 1–8) shows the moment one frame period ago, blended between the two frames around it
//! (positions lerped, rotations slerped), so a 60 Hz projector sees motion every refresh instead
//! of each pose twice — at the price of one frame period on top of the filter's lag. *Predict*
//! (the default) carries the newest frame forward to now along the motion between the last two
//! frames, at most one frame period ahead. A slot whose performer changed between the two frames
//! is neither blended nor carried forward; visibility is never extrapolated.
//!
//! Each sample also says which moment it shows on the bridge's clock (from the frames'
//! `bridge_time_micros`), so the page can report how old what it draws is.

use glam::Quat;
use shared::StageFrame;

/// How far behind the newest frame the stage draws in [`Timing::Delay`]: one sensor frame,
/// milliseconds.
pub const DELAY_MS: f64 = 1000.0 / 30.0;

/// In [`Timing::Predict`], the newest frame is carried forward at most this many frame periods.
pub const MAX_PREDICT_PERIODS: f64 = 1.0;

pub use shared::protocol::StageTiming as Timing;

/// What to draw now, and which moment of the bridge's clock it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The frame to draw.
    pub frame: StageFrame,
    /// The bridge's clock at the moment the frame shows, microseconds since the Unix epoch
    /// (between or beyond the frames' own `bridge_time_micros`).
    pub shown_bridge_micros: f64,
}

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

    /// What to draw at `now_ms` (the clock `push` was given).
    pub fn sample(&self, now_ms: f64, timing: Timing) -> Option<Sample> {
        let (latest, t1) = self.latest.as_ref()?;
        let Some((previous, t0)) = self.previous.as_ref() else {
            return Some(Sample {
                frame: latest.clone(),
                shown_bridge_micros: latest.bridge_time_micros as f64,
            });
        };
        let span = (t1 - t0).max(1.0);
        let alpha = match timing {
            Timing::Delay => (((now_ms - DELAY_MS) - t0) / span).clamp(0.0, 1.0),
            Timing::Predict => 1.0 + ((now_ms - t1) / span).clamp(0.0, MAX_PREDICT_PERIODS),
        };
        let (b0, b1) = (
            previous.bridge_time_micros as f64,
            latest.bridge_time_micros as f64,
        );
        Some(Sample {
            frame: blend(previous, latest, alpha as f32),
            shown_bridge_micros: b0 + (b1 - b0) * alpha,
        })
    }
}

/// `latest` with every slot that holds the same performer in both frames moved `alpha` of the
/// way from `previous`: between them for `alpha` in 0..1, carried on past `latest` beyond 1.
pub fn blend(previous: &StageFrame, latest: &StageFrame, alpha: f32) -> StageFrame {
    let mut out = latest.clone();
    for (slot, before) in out.slots.iter_mut().zip(&previous.slots) {
        if slot.tracking_id.is_none() || slot.tracking_id != before.tracking_id {
            continue;
        }
        let within = alpha.min(1.0);
        slot.visibility = before.visibility + (slot.visibility - before.visibility) * within;
        if let (Some(joints), Some(old)) = (slot.joints.as_mut(), before.joints.as_ref()) {
            for (joint, old) in joints.iter_mut().zip(old) {
                joint.position_m = old.position_m.lerp(joint.position_m, alpha);
            }
        }
        if let (Some(pose), Some(old)) = (slot.pose.as_mut(), before.pose.as_ref()) {
            pose.hips_position_m = old.hips_position_m.lerp(pose.hips_position_m, alpha);
            for (q, old) in pose.bone_rotations.iter_mut().zip(&old.bone_rotations) {
                *q = if alpha <= 1.0 {
                    old.slerp(*q, alpha).normalize()
                } else {
                    // The last frame's turn, again, for the part of a period beyond it.
                    let turn = *q * old.inverse();
                    (Quat::IDENTITY.slerp(turn, alpha - 1.0) * *q).normalize()
                };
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
        frame.bridge_time_micros = 1_000_000 + seq * 33_333;
        let mut pose = HumanoidPose::rest(Vec3::new(x, 0.9, -2.0));
        pose.bone_rotations[3] = Quat::from_rotation_y(angle);
        frame.slots[0] = SlotFrame {
            index: 0,
            state: SlotState::Tracked,
            visibility: 1.0,
            tracking_id: Some(id),
            performer: None,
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
        let mid = history
            .sample(1033.3 + DELAY_MS / 2.0, Timing::Delay)
            .unwrap()
            .frame;
        let slot = &mid.slots[0];
        let x = slot.joint(JointId::Head).unwrap().position_m.x;
        assert!((x - 0.5).abs() < 0.02, "{x}");
        let pose = slot.pose.unwrap();
        assert!((pose.hips_position_m.x - 0.5).abs() < 0.02);
        let angle = pose.bone_rotations[3].angle_between(Quat::IDENTITY);
        assert!((angle - 0.5).abs() < 0.02, "{angle}");
        // Long after, the newest frame as it is; right away, the previous one.
        assert_eq!(
            history.sample(5000.0, Timing::Delay).unwrap().frame,
            frame(2, 7, 1.0, 1.0)
        );
        let early = history.sample(1033.3, Timing::Delay).unwrap().frame;
        assert!(early.slots[0].joint(JointId::Head).unwrap().position_m.x < 0.01);
    }

    #[test]
    fn a_new_performer_in_the_slot_is_not_blended_with_the_old() {
        let mut history = FrameHistory::default();
        history.push(frame(1, 7, 0.0, 0.0), 1000.0);
        history.push(frame(2, 8, 1.0, 1.0), 1033.3);
        let mid = history
            .sample(1033.3 + DELAY_MS / 2.0, Timing::Delay)
            .unwrap()
            .frame;
        assert_eq!(mid, frame(2, 8, 1.0, 1.0));
    }

    #[test]
    fn prediction_carries_the_last_motion_on_to_now_and_no_further_than_a_period() {
        let mut history = FrameHistory::default();
        history.push(frame(1, 7, 0.0, 0.0), 1000.0);
        history.push(frame(2, 7, 1.0, 0.2), 1033.3);
        // Right on arrival: the newest frame, which shows the newest moment.
        let now = history.sample(1033.3, Timing::Predict).unwrap();
        assert_eq!(now.frame, frame(2, 7, 1.0, 0.2));
        assert_eq!(now.shown_bridge_micros, 1_066_666.0);
        // Half a period on: half the last step again, position and turn.
        let later = history
            .sample(1033.3 + DELAY_MS / 2.0, Timing::Predict)
            .unwrap();
        let slot = &later.frame.slots[0];
        let x = slot.joint(JointId::Head).unwrap().position_m.x;
        assert!((x - 1.5).abs() < 0.02, "{x}");
        let angle = slot.pose.unwrap().bone_rotations[3].angle_between(Quat::IDENTITY);
        assert!((angle - 0.3).abs() < 0.01, "{angle}");
        assert_eq!(slot.visibility, 1.0);
        assert!((later.shown_bridge_micros - (1_066_666.0 + 16_666.0)).abs() < 100.0);
        // Never more than a period ahead, however late the next frame is.
        let stale = history.sample(5000.0, Timing::Predict).unwrap();
        let x = stale.frame.slots[0]
            .joint(JointId::Head)
            .unwrap()
            .position_m
            .x;
        assert!((x - 2.0).abs() < 0.02, "{x}");
        // Delay shows a period less of the same motion.
        let delayed = history
            .sample(1033.3 + DELAY_MS / 2.0, Timing::Delay)
            .unwrap();
        assert!((later.shown_bridge_micros - delayed.shown_bridge_micros - 33_333.0).abs() < 100.0);
    }
}
