//! Planted feet held still: while a performer's foot is on the floor and still (the filtered
//! foot joint low and slow, `shared::avatar::feet::PlantDetector`), its foot and ankle joints
//! keep the floor position they were planted at, against the sensor's jitter, so that every
//! output — the stage, BVH, VMC, OSC — sees a foot that stays put. The anchor follows only a foot
//! that has moved more than 3 cm from it (a pivot, a slow shuffle), by the excess. Pure.

use glam::Vec3;
use shared::JointId;
use shared::avatar::feet::PlantDetector;

use crate::source::RawJoint;

/// A planted foot's joints stay within this of where they are measured, metres.
const ANCHOR_SLACK_M: f32 = 0.03;

const FEET: [(JointId, JointId); 2] = [
    (JointId::FootLeft, JointId::AnkleLeft),
    (JointId::FootRight, JointId::AnkleRight),
];

/// One slot's feet.
#[derive(Clone, Debug, Default)]
pub struct PlantedFeet {
    detector: PlantDetector,
    /// Per foot: where its foot and ankle joints are held (x and z; y stays measured).
    anchors: [Option<[Vec3; 2]>; 2],
}

impl PlantedFeet {
    /// Holds the planted feet of `joints` (filtered, stage space) at `t_micros`; returns which
    /// feet are planted.
    pub fn hold(&mut self, t_micros: u64, joints: &mut [RawJoint; JointId::COUNT]) -> [bool; 2] {
        let as_stage = joints.map(|j| shared::StageJoint {
            position_m: j.position_m,
            state: j.state,
        });
        let planted = self.detector.update(t_micros, &as_stage);
        for (k, (foot, ankle)) in FEET.into_iter().enumerate() {
            if !planted[k] {
                self.anchors[k] = None;
                continue;
            }
            let measured = [foot, ankle].map(|j| joints[j.index()].position_m.with_y(0.0));
            let anchors = self.anchors[k].get_or_insert(measured);
            for ((anchor, at), joint) in anchors.iter_mut().zip(measured).zip([foot, ankle]) {
                let away = at - *anchor;
                if away.length() > ANCHOR_SLACK_M {
                    *anchor += away - away.normalize_or_zero() * ANCHOR_SLACK_M;
                }
                let position = &mut joints[joint.index()].position_m;
                *position = Vec3::new(anchor.x, position.y, anchor.z);
            }
        }
        planted
    }
}

#[cfg(test)]
mod tests {
    use shared::TrackingState;

    use super::*;

    fn standing(x: f32) -> [RawJoint; JointId::COUNT] {
        let mut joints = [RawJoint {
            position_m: Vec3::new(x, 1.0, -2.0),
            orientation: None,
            state: TrackingState::Tracked,
        }; JointId::COUNT];
        for (foot, ankle) in FEET {
            joints[foot.index()].position_m.y = 0.04;
            joints[ankle.index()].position_m.y = 0.08;
        }
        joints
    }

    #[test]
    fn a_planted_foot_holds_against_jitter_and_follows_a_real_move() {
        let mut feet = PlantedFeet::default();
        let mut t = 0;
        let foot = JointId::FootLeft.index();
        for i in 0..30 {
            // ±2 mm of jitter (what is left after the filter).
            let jitter = if i % 2 == 0 { 0.002 } else { -0.002 };
            let mut joints = standing(jitter);
            let planted = feet.hold(t, &mut joints);
            if i > 0 {
                // Planted from the second frame (the first has no speed), held there.
                assert_eq!(planted, [true, true]);
                assert_eq!(
                    joints[foot].position_m.x, -0.002,
                    "held where it was planted"
                );
                assert_eq!(joints[foot].position_m.y, 0.04, "height as measured");
            }
            t += 33_333;
        }
        // A slow shuffle of 10 cm (0.15 m/s, still planted): held within 3 cm of where it is.
        let mut x = 0.0;
        for i in 1..=20 {
            let mut joints = standing(-0.002 + 0.005 * i as f32);
            assert_eq!(feet.hold(t, &mut joints), [true, true]);
            x = joints[foot].position_m.x;
            t += 33_333;
        }
        assert!((x - 0.068).abs() < 1e-4, "{x}");
    }
}
