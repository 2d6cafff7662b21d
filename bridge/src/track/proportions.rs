//! Body proportions: the lengths a person keeps however they move, their signature for telling
//! performers apart when the sensor loses and finds them again. Each length is measured only
//! from Tracked joints, so a body half in view (limbs Inferred at the edge of the picture or
//! behind someone) still gives its torso and shoulders.
//!
//! Lengths are not equally trustworthy. A length summed over several short noisy segments
//! comes out long by about its joints' noise squared over its length, and far from a sensor
//! (several centimetres of depth noise at 5 m) that bias differs from performer to performer by
//! more than two performers of one build differ. Stature (the head over the standing foot) is
//! measured upright along the vertical, which depth noise barely touches, so a learnt signature
//! also keeps each length's scatter, and two signatures are compared weighting each length by
//! how steady it has been.

use shared::{JointId, TrackingState};

use crate::source::RawJoint;

/// How many lengths a body is measured by.
pub const LENGTHS: usize = 5;
/// The lengths, in the order of [`Proportions::lengths_m`].
const NAMES: [&str; LENGTHS] = ["torso", "shoulders", "arm", "leg", "stature"];
/// A length's scatter is never taken for less than this (relative), so that a length that has
/// not varied yet (a rigid body, a few frames) does not outweigh all the others.
const MIN_SCATTER: f32 = 0.005;
/// Stature is measured only while the spine is this near vertical (its height over its length)...
const UPRIGHT_SPINE: f32 = 0.95;
/// ...and the standing leg this near straight (hip over ankle against thigh plus shin).
const UPRIGHT_LEG: f32 = 0.9;
/// ...and both feet down, their ankles this level with each other, metres.
const FEET_LEVEL_M: f32 = 0.04;

/// A body measured for re-identification: spine base to head (straight), shoulder to shoulder,
/// upper plus lower arm and thigh plus shin (each the mean of both sides), and stature (the head
/// over the lower ankle, only while upright), metres; `None` where not seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proportions {
    /// Torso, shoulders, arm, leg, stature, metres.
    pub lengths_m: [Option<f32>; LENGTHS],
    /// How much each length scatters from frame to frame, relative; known once learnt over
    /// frames (`None` for one frame's measurement).
    pub scatter: [Option<f32>; LENGTHS],
}

impl Proportions {
    /// Measures a body from its Tracked joints; `None` when no length is tracked whole.
    pub fn measure(joints: &[RawJoint; JointId::COUNT]) -> Option<Self> {
        use JointId::*;
        let length = |chain: &[JointId]| -> Option<f32> {
            let mut total = 0.0;
            for pair in chain.windows(2) {
                let (a, b) = (joints[pair[0].index()], joints[pair[1].index()]);
                if a.state != TrackingState::Tracked || b.state != TrackingState::Tracked {
                    return None;
                }
                total += a.position_m.distance(b.position_m);
            }
            Some(total)
        };
        let mean = |a: Option<f32>, b: Option<f32>| match (a, b) {
            (Some(a), Some(b)) => Some((a + b) / 2.0),
            (one, other) => one.or(other),
        };
        let lengths_m = [
            length(&[SpineBase, Head]),
            length(&[ShoulderLeft, ShoulderRight]),
            mean(
                length(&[ShoulderLeft, ElbowLeft, WristLeft]),
                length(&[ShoulderRight, ElbowRight, WristRight]),
            ),
            mean(
                length(&[HipLeft, KneeLeft, AnkleLeft]),
                length(&[HipRight, KneeRight, AnkleRight]),
            ),
            stature(joints),
        ];
        lengths_m.iter().any(Option::is_some).then_some(Self {
            lengths_m,
            scatter: [None; LENGTHS],
        })
    }

    /// Mean relative difference of the lengths both have (0.1 = 10 %), each weighted by the
    /// inverse of its scatter where either side knows it (the larger of the two), equally where
    /// neither does; `None` if they share none.
    pub fn difference(&self, other: &Self) -> Option<f32> {
        let rel = |a: f32, b: f32| (a - b).abs() / a.max(b).max(1e-3);
        let (mut sum, mut weights) = (0.0, 0.0);
        for k in 0..LENGTHS {
            let (Some(a), Some(b)) = (self.lengths_m[k], other.lengths_m[k]) else {
                continue;
            };
            let scatter = match (self.scatter[k], other.scatter[k]) {
                (Some(x), Some(y)) => x.max(y),
                (one, other) => one.or(other).unwrap_or(MIN_SCATTER),
            }
            .max(MIN_SCATTER);
            let weight = 1.0 / (scatter * scatter);
            sum += weight * rel(a, b);
            weights += weight;
        }
        (weights > 0.0).then(|| sum / weights)
    }

    /// Moves these lengths `weight` (0..1) of the way toward `new`; a length seen for the first
    /// time is taken as it is.
    pub fn blend(&mut self, new: &Self, weight: f32) {
        for (k, seen) in new.lengths_m.iter().enumerate() {
            match (self.lengths_m[k].as_mut(), *seen) {
                (Some(known), Some(seen)) => {
                    let deviation = (seen - *known) / known.max(1e-3);
                    *known += (seen - *known) * weight;
                    // The scatter as a running root mean square of relative deviations.
                    let variance = self.scatter[k].map_or(deviation * deviation, |s| {
                        s * s + (deviation * deviation - s * s) * weight
                    });
                    self.scatter[k] = Some(variance.sqrt());
                }
                (None, Some(seen)) => self.lengths_m[k] = Some(seen),
                (_, None) => {}
            }
        }
    }

    /// Which lengths are known, for messages.
    pub fn known(&self) -> Vec<&'static str> {
        NAMES
            .iter()
            .zip(&self.lengths_m)
            .filter(|(_, l)| l.is_some())
            .map(|(n, _)| *n)
            .collect()
    }
}

/// The head over the lower ankle, while the body stands upright on a straight leg: along the
/// vertical, so a sensor's depth noise (mostly horizontal) hardly enters it, and ankle against
/// head, so a sensor's small tilt cancels out.
fn stature(joints: &[RawJoint; JointId::COUNT]) -> Option<f32> {
    use JointId::*;
    let at = |joint: JointId| {
        let joint = joints[joint.index()];
        (joint.state == TrackingState::Tracked).then_some(joint.position_m)
    };
    let (head, base) = (at(Head)?, at(SpineBase)?);
    if head.y - base.y < UPRIGHT_SPINE * head.distance(base) {
        return None;
    }
    let mut ankles_y = 0.0;
    for (hip, knee, ankle) in [
        (HipLeft, KneeLeft, AnkleLeft),
        (HipRight, KneeRight, AnkleRight),
    ] {
        let (hip, knee, ankle) = (at(hip)?, at(knee)?, at(ankle)?);
        if hip.y - ankle.y < UPRIGHT_LEG * (hip.distance(knee) + knee.distance(ankle)) {
            return None;
        }
        ankles_y += ankle.y / 2.0;
    }
    let (left, right) = (at(AnkleLeft)?, at(AnkleRight)?);
    ((left.y - right.y).abs() <= FEET_LEVEL_M).then_some(head.y - ankles_y)
}

/// The slowest a performer's signature is averaged: over about this many frames.
pub const SIGNATURE_FRAMES: f32 = 300.0;
/// Each frame's lengths are the median of this many recent frames, so that a sensor's outlier
/// (a joint thrown half a metre for a frame) never enters a signature.
const MEDIAN_FRAMES: usize = 7;

/// A performer's proportions learnt over the performance: a running mean of per-frame medians.
#[derive(Clone, Copy, Debug, Default)]
pub struct Signature {
    recent: [Option<Proportions>; MEDIAN_FRAMES],
    next: usize,
    mean: Option<Proportions>,
    frames: u32,
}

impl Signature {
    /// Each length's values over the recent frames, sorted.
    fn recent_values(&self, k: usize) -> Vec<f32> {
        let mut values: Vec<f32> = self
            .recent
            .iter()
            .flatten()
            .filter_map(|p| p.lengths_m[k])
            .collect();
        values.sort_by(f32::total_cmp);
        values
    }

    /// Adds one frame's measurement.
    pub fn add(&mut self, measured: Proportions) {
        self.recent[self.next] = Some(measured);
        self.next = (self.next + 1) % MEDIAN_FRAMES;
        let median = Proportions {
            lengths_m: std::array::from_fn(|k| {
                let values = self.recent_values(k);
                // A median of fewer than three is no guard against one outlier.
                (values.len() >= 3).then(|| values[values.len() / 2])
            }),
            scatter: [None; LENGTHS],
        };
        if median.lengths_m.iter().all(Option::is_none) {
            return;
        }
        self.frames += 1;
        // A running mean at first, then a slow average over the performance.
        let weight = (1.0 / self.frames as f32).max(1.0 / SIGNATURE_FRAMES);
        match self.mean.as_mut() {
            Some(known) => known.blend(&median, weight),
            None => self.mean = Some(median),
        }
    }

    /// The learnt proportions, once three frames were measured.
    pub fn mean(&self) -> Option<Proportions> {
        self.mean
    }

    /// The best guess so far: the learnt proportions, else the lower median of the first frames.
    pub fn estimate(&self) -> Option<Proportions> {
        self.mean.or_else(|| {
            let lengths_m = std::array::from_fn(|k| {
                let values = self.recent_values(k);
                values.get(values.len().saturating_sub(1) / 2).copied()
            });
            let guess = Proportions {
                lengths_m,
                scatter: [None; LENGTHS],
            };
            guess.lengths_m.iter().any(Option::is_some).then_some(guess)
        })
    }

    /// Frames measured.
    pub fn frames(&self) -> u32 {
        self.frames
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    fn standing(scale: f32, limbs: TrackingState) -> [RawJoint; JointId::COUNT] {
        let mut joints = [RawJoint::default(); JointId::COUNT];
        for joint in JointId::ALL {
            let i = joint.index() as f32;
            let torso = matches!(
                joint,
                JointId::SpineBase
                    | JointId::SpineMid
                    | JointId::SpineShoulder
                    | JointId::Neck
                    | JointId::Head
                    | JointId::ShoulderLeft
                    | JointId::ShoulderRight
            );
            joints[joint.index()] = RawJoint {
                position_m: Vec3::new((i % 5.0) * 0.1, i * 0.07, 0.0) * scale,
                orientation: None,
                state: if torso { TrackingState::Tracked } else { limbs },
            };
        }
        joints
    }

    #[test]
    fn a_body_half_in_view_is_compared_on_what_it_shows() {
        let whole = Proportions::measure(&standing(1.0, TrackingState::Tracked)).expect("seen");
        let half = Proportions::measure(&standing(1.02, TrackingState::Inferred)).expect("torso");
        assert_eq!(half.known(), ["torso", "shoulders"]);
        let difference = whole.difference(&half).expect("shared lengths");
        assert!((difference - 0.02 / 1.02).abs() < 1e-4, "{difference}");
        let mut learnt = half;
        learnt.blend(&whole, 0.5);
        assert_eq!(learnt.known(), ["torso", "shoulders", "arm", "leg"]);
        let nothing = [RawJoint::default(); JointId::COUNT];
        assert_eq!(Proportions::measure(&nothing), None);
    }

    /// A body standing upright on both feet, its lengths scaled by `s`: the head 1.58 `s` over
    /// the ankles.
    fn upright(s: f32) -> [RawJoint; JointId::COUNT] {
        use JointId::*;
        let mut joints = [RawJoint::default(); JointId::COUNT];
        let mut put = |joint: JointId, x: f32, y: f32| {
            joints[joint.index()] = RawJoint {
                position_m: Vec3::new(x, y, -3.0),
                orientation: None,
                state: TrackingState::Tracked,
            };
        };
        put(SpineBase, 0.0, 0.95 * s);
        put(Head, 0.0, 0.95 * s + 0.68 * s);
        for side in [-1.0, 1.0] {
            let (hip, knee, ankle) = if side < 0.0 {
                (HipLeft, KneeLeft, AnkleLeft)
            } else {
                (HipRight, KneeRight, AnkleRight)
            };
            put(hip, side * 0.09 * s, 0.91 * s);
            put(knee, side * 0.09 * s, 0.47 * s);
            put(ankle, side * 0.09 * s, 0.05 * s);
        }
        joints
    }

    #[test]
    fn stature_is_measured_standing_on_both_feet_only() {
        let stature = |joints: &[RawJoint; JointId::COUNT]| {
            Proportions::measure(joints).and_then(|p| p.lengths_m[4])
        };
        let standing = upright(1.72);
        let measured = stature(&standing).expect("upright");
        assert!((measured - 1.58 * 1.72).abs() < 1e-4, "{measured}");
        // One foot lifted 10 cm (a step): the lower ankle alone would read the person taller
        // by whatever noise lowered it, so nothing is measured.
        let mut stepping = standing;
        stepping[JointId::AnkleRight.index()].position_m.y += 0.10;
        stepping[JointId::KneeRight.index()].position_m.z += 0.2;
        assert_eq!(stature(&stepping), None);
        // Knees bent (a crouch): not upright.
        let mut crouching = standing;
        for knee in [JointId::KneeLeft, JointId::KneeRight] {
            crouching[knee.index()].position_m.z += 0.5;
        }
        for joint in [
            JointId::SpineBase,
            JointId::HipLeft,
            JointId::HipRight,
            JointId::Head,
        ] {
            crouching[joint.index()].position_m.y -= 0.1;
        }
        assert_eq!(stature(&crouching), None);
        // Bent over: not upright either.
        let mut bowing = standing;
        bowing[JointId::Head.index()].position_m.z += 0.5;
        assert_eq!(stature(&bowing), None);
    }

    #[test]
    fn a_steady_length_outweighs_a_scattered_one() {
        let known = |lengths: [f32; 2], scatter: [f32; 2]| Proportions {
            lengths_m: [Some(lengths[0]), Some(lengths[1]), None, None, None],
            scatter: [Some(scatter[0]), Some(scatter[1]), None, None, None],
        };
        // Torso 1 % apart and steady to 0.5 %; shoulders 10 % apart but scattering by 10 %.
        let a = known([0.60, 0.36], [0.005, 0.10]);
        let b = known([0.606, 0.396], [0.005, 0.10]);
        let difference = a.difference(&b).expect("shared");
        assert!((0.009..0.0125).contains(&difference), "{difference}");
        // Neither scatter known: the plain mean.
        let plain = |p: Proportions| Proportions {
            scatter: [None; LENGTHS],
            ..p
        };
        let difference = plain(a).difference(&plain(b)).expect("shared");
        assert!(
            (difference - (0.0099 + 0.0909) / 2.0).abs() < 1e-3,
            "{difference}"
        );
    }

    #[test]
    fn a_signature_learns_each_length_s_scatter() {
        let mut signature = Signature::default();
        for frame in 0..200 {
            let mut body = upright(1.72);
            // The shoulders' measurement wanders ±2 cm from frame to frame.
            let wobble = if frame % 2 == 0 { 0.02 } else { -0.02 };
            body[JointId::ShoulderLeft.index()] = RawJoint {
                position_m: Vec3::new(-0.18 + wobble, 1.4, -3.0),
                orientation: None,
                state: TrackingState::Tracked,
            };
            body[JointId::ShoulderRight.index()] = RawJoint {
                position_m: Vec3::new(0.18, 1.4, -3.0),
                orientation: None,
                state: TrackingState::Tracked,
            };
            signature.add(Proportions::measure(&body).expect("seen"));
        }
        let learnt = signature.mean().expect("learnt");
        let [torso, shoulders, _, _, stature] = learnt.scatter;
        assert!(torso.expect("torso") < 1e-4 && stature.expect("stature") < 1e-4);
        // The medians of seven take most of the wobble out, not all of it.
        assert!(shoulders.expect("shoulders") > 0.01, "{learnt:?}");
    }

    #[test]
    fn an_outlier_frame_does_not_enter_the_signature() {
        let body = standing(1.0, TrackingState::Tracked);
        let truth = Proportions::measure(&body).expect("seen");
        let mut thrown = body;
        thrown[JointId::Head.index()].position_m.y += 0.4;
        let mut signature = Signature::default();
        for frame in 0..32 {
            // The second frame is the worst place for an outlier: the median has two values.
            let joints = if frame == 1 || frame == 12 {
                &thrown
            } else {
                &body
            };
            signature.add(Proportions::measure(joints).expect("seen"));
        }
        let learnt = signature.mean().expect("learnt");
        assert!(
            learnt.difference(&truth).expect("shared") < 1e-6,
            "{learnt:?}"
        );
        assert_eq!(
            signature.frames(),
            30,
            "the first two frames only fill the median"
        );
    }
}
