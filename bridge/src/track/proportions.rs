//! Body proportions: the lengths a person keeps however they move, their signature for telling
//! performers apart when the sensor loses and finds them again. Each length is measured only
//! from Tracked joints, so a body half in view (limbs Inferred at the edge of the picture or
//! behind someone) still gives its torso and shoulders.

use shared::{JointId, TrackingState};

use crate::source::RawJoint;

/// The lengths, in the order of [`Proportions::lengths_m`].
const NAMES: [&str; 4] = ["torso", "shoulders", "arm", "leg"];

/// A body measured for re-identification: spine base to head, shoulder to shoulder, upper plus
/// lower arm and thigh plus shin (each the mean of both sides), metres; `None` where not seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proportions {
    /// Torso, shoulders, arm, leg, metres.
    pub lengths_m: [Option<f32>; 4],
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
            length(&[SpineBase, SpineMid, SpineShoulder, Neck, Head]),
            length(&[ShoulderLeft, ShoulderRight]),
            mean(
                length(&[ShoulderLeft, ElbowLeft, WristLeft]),
                length(&[ShoulderRight, ElbowRight, WristRight]),
            ),
            mean(
                length(&[HipLeft, KneeLeft, AnkleLeft]),
                length(&[HipRight, KneeRight, AnkleRight]),
            ),
        ];
        lengths_m
            .iter()
            .any(Option::is_some)
            .then_some(Self { lengths_m })
    }

    /// Mean relative difference of the lengths both have (0.1 = 10 %); `None` if they share none.
    pub fn difference(&self, other: &Self) -> Option<f32> {
        let rel = |a: f32, b: f32| (a - b).abs() / a.max(b).max(1e-3);
        let shared: Vec<f32> = self
            .lengths_m
            .iter()
            .zip(&other.lengths_m)
            .filter_map(|(a, b)| Some(rel((*a)?, (*b)?)))
            .collect();
        (!shared.is_empty()).then(|| shared.iter().sum::<f32>() / shared.len() as f32)
    }

    /// Moves these lengths `weight` (0..1) of the way toward `new`; a length seen for the first
    /// time is taken as it is.
    pub fn blend(&mut self, new: &Self, weight: f32) {
        for (known, seen) in self.lengths_m.iter_mut().zip(new.lengths_m) {
            match (known.as_mut(), seen) {
                (Some(known), Some(seen)) => *known += (seen - *known) * weight,
                (None, Some(seen)) => *known = Some(seen),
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
            let guess = Proportions { lengths_m };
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
