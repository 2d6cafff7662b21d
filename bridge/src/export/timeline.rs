//! A take run through the pipeline as the show would run it, and each slot's performer on a
//! steady clock, as a file's fixed frame rate wants. Pure.
//!
//! Every slot's motion spans the whole take, so files exported from one take line up frame for
//! frame in an editor. Between two frames of a slot the pose is interpolated (hips lerped,
//! rotations slerped); before a performer's first frame and while a slot is empty the nearest
//! pose is held.

use shared::humanoid::HumanoidPose;
use shared::show::ShowState;
use shared::{JointId, SLOT_COUNT, SlotState, StageJoint};

use super::skeleton::Skeleton;
use crate::calibrate::Calibration;
use crate::pipeline::Pipeline;
use crate::source::RawFrame;

/// The frame period used when a take has a single frame, microseconds (30 frames/s).
const FALLBACK_PERIOD_MICROS: u64 = 33_333;

/// The default mannequin's leg, hip to knee to ankle, metres.
const MANNEQUIN_LEG_M: f32 = 0.84;

/// What the pipeline made of one slot in one frame.
#[derive(Clone, Debug)]
pub struct SlotSample {
    /// The solved (or held) pose.
    pub pose: HumanoidPose,
    /// The filtered joints it was solved from.
    pub joints: [StageJoint; JointId::COUNT],
    /// Whether the performer was seen in this frame (not held while occluded or leaving).
    pub seen: bool,
    /// How visible the avatar is (0..1: fading in and out), as the stage draws it.
    pub visibility: f32,
}

/// A whole take through the pipeline.
#[derive(Clone, Debug, Default)]
pub struct Solved {
    /// The sensor's time of each frame, microseconds.
    pub t_micros: Vec<u64>,
    /// Per slot, one entry per frame; `None` while the slot is empty.
    pub slots: [Vec<Option<SlotSample>>; SLOT_COUNT],
}

/// Runs `frames` through a pipeline with the show's calibration, tracking and filter.
pub fn solve(frames: &[RawFrame], show: &ShowState) -> Solved {
    let mut pipeline = Pipeline::new(
        Calibration::from(&show.calibration),
        show.track,
        show.filter,
    );
    let mut solved = Solved::default();
    for raw in frames {
        let frame = pipeline.process(raw, raw.sensor_time_micros);
        solved.t_micros.push(raw.sensor_time_micros);
        for (track, slot) in solved.slots.iter_mut().zip(&frame.slots) {
            track.push(match (slot.state, slot.pose, slot.joints) {
                (SlotState::Empty, ..) | (_, None, _) | (_, _, None) => None,
                (state, Some(pose), Some(joints)) => Some(SlotSample {
                    pose,
                    joints,
                    seen: state.is_tracking(),
                    visibility: slot.visibility,
                }),
            });
        }
    }
    solved
}

/// One slot's performer, ready for a file.
#[derive(Clone, Debug)]
pub struct SlotMotion {
    /// The slot, `0..SLOT_COUNT`.
    pub slot: usize,
    /// Seconds between poses.
    pub frame_time_s: f64,
    /// One pose per frame over the whole take.
    pub poses: Vec<HumanoidPose>,
    /// How visible the avatar is in each frame (0 while the slot is empty), as the stage fades
    /// it.
    pub visibility: Vec<f32>,
    /// The performer's skeleton, measured over the frames they were seen.
    pub skeleton: Skeleton,
    /// How many of the take's frames had this slot's performer seen.
    pub seen_frames: usize,
    /// The performer's leg (hip to knee to ankle), the median over the frames they were seen,
    /// metres: a model is scaled to it, as on the stage.
    pub leg_m: f32,
    /// How high the performer's soles are in each frame (0 on the floor), metres: a model's
    /// lowest foot goes there, as on the stage.
    pub soles_m: Vec<f32>,
    /// Which of the performer's feet (left, right) are planted in each frame: a model's foot is
    /// held there, as on the stage.
    pub planted: Vec<[bool; 2]>,
}

/// The take's frame period: the median gap between its frames, microseconds.
pub fn frame_period_micros(t_micros: &[u64]) -> u64 {
    let mut gaps: Vec<u64> = t_micros
        .windows(2)
        .map(|w| w[1].saturating_sub(w[0]))
        .filter(|gap| *gap > 0)
        .collect();
    gaps.sort_unstable();
    gaps.get(gaps.len().saturating_sub(1) / 2)
        .copied()
        .unwrap_or(FALLBACK_PERIOD_MICROS)
}

/// `a` to `b` by `f` (0..1): hips lerped, rotations slerped the short way, hands from the
/// nearer.
fn interpolate(a: &HumanoidPose, b: &HumanoidPose, f: f32) -> HumanoidPose {
    HumanoidPose {
        hips_position_m: a.hips_position_m.lerp(b.hips_position_m, f),
        bone_rotations: std::array::from_fn(|i| {
            let (qa, mut qb) = (a.bone_rotations[i], b.bone_rotations[i]);
            if qa.dot(qb) < 0.0 {
                qb = -qb;
            }
            qa.slerp(qb, f).normalize()
        }),
        hands: if f < 0.5 { a.hands } else { b.hands },
    }
}

/// Every slot that had a performer, on a steady clock at the take's frame rate.
pub fn slot_motions(solved: &Solved) -> Vec<SlotMotion> {
    slot_motions_every(solved, frame_period_micros(&solved.t_micros))
}

/// Every slot that had a performer, one pose every `period` microseconds (a film's rate).
pub fn slot_motions_every(solved: &Solved, period: u64) -> Vec<SlotMotion> {
    let times = &solved.t_micros;
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Vec::new();
    };
    let period = period.max(1);
    let count = (last.saturating_sub(first) / period) as usize + 1;
    let mut motions = Vec::new();
    for (slot, track) in solved.slots.iter().enumerate() {
        let Some(mut held) = track.iter().flatten().next().map(|s| s.pose) else {
            continue;
        };
        let mut poses = Vec::with_capacity(count);
        let mut visibility = Vec::with_capacity(count);
        let mut soles_m = Vec::with_capacity(count);
        let mut sole_m = 0.0;
        let mut planted = Vec::with_capacity(count);
        let mut detector = shared::avatar::feet::PlantDetector::default();
        let mut feet = [false; 2];
        for k in 0..count {
            let t = first + k as u64 * period;
            // The last frame at or before t.
            let i = times.partition_point(|&ti| ti <= t).saturating_sub(1);
            let mut shown = 0.0;
            if let Some(a) = &track[i] {
                shown = a.visibility;
                sole_m = shared::avatar::feet::sole_height_m(&a.joints);
                feet = detector.update(t, &a.joints);
                held = match track
                    .get(i + 1)
                    .and_then(|b| b.as_ref().map(|b| (b, times[i + 1])))
                {
                    Some((b, tb)) if tb > times[i] => {
                        let f = (t - times[i]) as f32 / (tb - times[i]) as f32;
                        shown = a.visibility + (b.visibility - a.visibility) * f;
                        interpolate(&a.pose, &b.pose, f)
                    }
                    _ => a.pose,
                };
            }
            poses.push(held);
            visibility.push(shown);
            soles_m.push(sole_m);
            planted.push(feet);
        }
        let seen: Vec<&SlotSample> = track.iter().flatten().filter(|s| s.seen).collect();
        let mut legs: Vec<f32> = seen
            .iter()
            .map(|s| shared::avatar::retarget::performer_leg_m(&s.joints))
            .collect();
        legs.sort_by(f32::total_cmp);
        // A performer never seen (only held) gets the mannequin's legs.
        let leg_m = legs
            .get(legs.len().saturating_sub(1) / 2)
            .copied()
            .unwrap_or(MANNEQUIN_LEG_M);
        motions.push(SlotMotion {
            slot,
            frame_time_s: period as f64 / 1e6,
            poses,
            visibility,
            skeleton: Skeleton::measure(seen.iter().map(|s| (&s.pose, &s.joints))),
            seen_frames: seen.len(),
            leg_m,
            soles_m,
            planted,
        });
    }
    motions
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    fn sample(x: f32, turn: f32) -> Option<SlotSample> {
        Some(SlotSample {
            pose: HumanoidPose {
                bone_rotations: [Quat::from_rotation_y(turn);
                    shared::humanoid::HumanoidBone::COUNT],
                ..HumanoidPose::rest(Vec3::new(x, 1.0, 0.0))
            },
            joints: [StageJoint {
                position_m: Vec3::ZERO,
                state: shared::TrackingState::NotTracked,
            }; JointId::COUNT],
            seen: true,
            visibility: 1.0,
        })
    }

    #[test]
    fn slots_are_resampled_over_the_whole_take_and_held_across_gaps() {
        // Frames at 0, 40, 80, 120 ms and 200 ms (one dropped); slot 2 empty in the third.
        let mut solved = Solved {
            t_micros: vec![0, 40_000, 80_000, 120_000, 200_000],
            ..Solved::default()
        };
        solved.slots[2] = vec![
            None,
            sample(1.0, 0.0),
            None,
            sample(3.0, 1.0),
            sample(5.0, 2.0),
        ];
        let motions = slot_motions(&solved);
        assert_eq!(motions.len(), 1);
        let motion = &motions[0];
        assert_eq!(motion.slot, 2);
        assert!((motion.frame_time_s - 0.04).abs() < 1e-12);
        let xs: Vec<f32> = motion.poses.iter().map(|p| p.hips_position_m.x).collect();
        // Held before the first frame, held over the empty frame, interpolated over the drop.
        assert_eq!(xs, vec![1.0, 1.0, 1.0, 3.0, 4.0, 5.0]);
        // Hidden before the performer came and while the slot was empty.
        assert_eq!(motion.visibility, vec![0.0, 1.0, 0.0, 1.0, 1.0, 1.0]);
        let between = motion.poses[4].bone_rotations[0];
        assert!(between.angle_between(Quat::from_rotation_y(1.5)) < 1e-5);
        assert_eq!(motion.seen_frames, 3);
    }

    #[test]
    fn the_period_is_the_median_gap() {
        assert_eq!(
            frame_period_micros(&[0, 33_000, 66_000, 100_000, 200_000]),
            33_000
        );
        assert_eq!(frame_period_micros(&[5]), FALLBACK_PERIOD_MICROS);
    }
}
