//! The walker's joints paired between a node and the reference view at the same moments: each
//! node sample on the reference's clock (the node's clock offset added), the reference's
//! trajectory interpolated to it. Only joints both views track, only moments the reference saw
//! on both sides within a short gap. Pure.

use glam::Vec3;
use shared::JointId;

use super::walk::JointPair;

/// One view's sample of the walker: when, on that view's clock, and the joints it tracked
/// (levelled by its floor; `None` for a joint only inferred or not seen).
#[derive(Clone, Debug, PartialEq)]
pub struct WalkerSample {
    /// The view's own clock, microseconds.
    pub t_micros: i64,
    /// Each joint it tracked, metres.
    pub joints: [Option<Vec3>; JointId::COUNT],
}

/// The longest gap between two reference samples that a node sample is interpolated across,
/// microseconds (two frames at 30 Hz, with room).
pub const MAX_GAP_MICROS: i64 = 70_000;
/// The most pairs one walk gives (40 s of every joint at 30 Hz): more says nothing new.
pub const MAX_PAIRS: usize = 40 * 30 * JointId::COUNT;

/// Pairs of the same joint at the same moment: `node` samples (on the node's clock, which is
/// `node_to_reference_micros` behind the reference's) against the `reference` view's, both in
/// time order.
pub fn pair_walk(
    reference: &[WalkerSample],
    node: &[WalkerSample],
    node_to_reference_micros: i64,
) -> Vec<JointPair> {
    let mut pairs = Vec::new();
    let mut after = 0usize;
    for sample in node {
        let t = sample.t_micros + node_to_reference_micros;
        // The first reference sample at or after t (both sequences run forward).
        while after < reference.len() && reference[after].t_micros < t {
            after += 1;
        }
        let (Some(next), Some(previous)) = (
            reference.get(after),
            after
                .checked_sub(1)
                .and_then(|i| reference.get(i))
                .or_else(|| {
                    // Exactly on a reference sample: that one on both sides.
                    reference.get(after).filter(|r| r.t_micros == t)
                }),
        ) else {
            continue;
        };
        let gap = next.t_micros - previous.t_micros;
        if gap > MAX_GAP_MICROS {
            continue;
        }
        let blend = if gap == 0 {
            0.0
        } else {
            (t - previous.t_micros) as f32 / gap as f32
        };
        for joint in 0..JointId::COUNT {
            let (Some(node_m), Some(before), Some(later)) = (
                sample.joints[joint],
                previous.joints[joint],
                next.joints[joint],
            ) else {
                continue;
            };
            pairs.push(JointPair {
                node_m,
                stage_m: before.lerp(later, blend),
            });
            if pairs.len() >= MAX_PAIRS {
                return pairs;
            }
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_micros: i64, x: f32) -> WalkerSample {
        let mut joints = [None; JointId::COUNT];
        joints[0] = Some(Vec3::new(x, 1.0, 0.0));
        joints[3] = Some(Vec3::new(x, 1.6, 0.0));
        WalkerSample { t_micros, joints }
    }

    #[test]
    fn node_samples_meet_the_reference_at_the_same_moment() {
        // The walker moves 1 m/s along x; the reference at 30 Hz from t = 0, the node at its
        // own times, its clock 200 ms behind.
        let reference: Vec<WalkerSample> = (0..30)
            .map(|i| sample(i * 33_333, i as f32 * 0.033_333))
            .collect();
        let node = vec![
            sample(-200_000 + 50_000, 0.05),
            sample(-200_000 + 510_000, 0.51),
            // Past the reference's last sample: nothing to pair.
            sample(-200_000 + 2_000_000, 2.0),
        ];
        let pairs = pair_walk(&reference, &node, 200_000);
        assert_eq!(pairs.len(), 4, "two joints of two samples");
        for pair in &pairs {
            assert!(
                (pair.node_m.x - pair.stage_m.x).abs() < 1e-3,
                "{pair:?}: interpolated to the node's moment"
            );
        }
        // With the offset wrong by a frame, the walker is 3 cm off.
        let off = pair_walk(&reference, &node, 233_333);
        assert!((off[0].stage_m.x - off[0].node_m.x - 0.0333).abs() < 1e-3);
    }

    #[test]
    fn only_joints_both_track_across_short_gaps_pair() {
        let mut reference = vec![sample(0, 0.0), sample(33_333, 0.033)];
        reference[1].joints[3] = None; // The head inferred on one side.
        reference.push(sample(33_333 + 100_000, 0.2)); // A dropped stretch.
        let node = vec![sample(10_000, 0.01), sample(100_000, 0.1)];
        let pairs = pair_walk(&reference, &node, 0);
        assert_eq!(pairs.len(), 1, "{pairs:?}");
        assert_eq!(pairs[0].node_m.y, 1.0);
    }
}
