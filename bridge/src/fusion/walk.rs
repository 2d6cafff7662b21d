//! Calibration by one person walking: where a sensor node stands on the stage, from the same
//! person's joints seen by it and by a reference view at the same moments. Pure.
//!
//! Both views are levelled by their own floor plane first (`calibrate::StageFromSensor`), so
//! what is left between them is a turn about the vertical and a shift: the floor stays level by
//! construction. The fit is the least-squares rigid one (Kabsch / Umeyama without scale, in the
//! floor's plane, the height a mean) inside RANSAC over joint pairs, so a left-right swap or a
//! joint guessed behind the body does not pull it; then refined over every pair that agrees.

use glam::{Quat, Vec3};

/// The same joint of the same person at the same moment: where the node saw it (levelled by
/// the node's floor) and where the reference view saw it (on the stage).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointPair {
    /// In the node's levelled space, metres.
    pub node_m: Vec3,
    /// On the stage, metres.
    pub stage_m: Vec3,
}

/// A node's place on the stage: levelled node space to stage space, a turn about +Y then a
/// shift.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageFromNode {
    /// The turn about +Y, radians.
    pub yaw_rad: f32,
    /// The shift after the turn, metres.
    pub translation_m: Vec3,
}

impl StageFromNode {
    /// A point of the node's levelled space on the stage.
    pub fn transform_point(&self, node_m: Vec3) -> Vec3 {
        Quat::from_rotation_y(self.yaw_rad) * node_m + self.translation_m
    }
}

/// What a walk gave: the node's place, and how well the pairs agree with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkFit {
    /// The node's place.
    pub stage_from_node: StageFromNode,
    /// The pairs' distance after the fit, root mean square over the inliers, millimetres.
    pub residual_mm: f32,
    /// Pairs that agree with the fit.
    pub inliers: usize,
    /// Pairs looked at.
    pub pairs: usize,
    /// How far apart the inliers lie on the floor (the walk's extent): the longer side of
    /// their bounding box, metres. A short walk fixes the turn poorly.
    pub extent_m: f32,
}

/// Why a walk cannot place a node.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WalkError {
    /// Too few pairs: nobody was seen by both views at once.
    #[error(
        "only {0} joints were seen by both sensors at once; walk where both see you, for about \
         20 s"
    )]
    TooFewPairs(usize),
    /// The pairs do not agree on any one place (two people, or the wrong person).
    #[error(
        "the sensors do not agree where the walker was ({inliers} of {pairs} joints fit): one \
         person only, please, seen by both"
    )]
    NoAgreement {
        /// Pairs that agree with the best fit.
        inliers: usize,
        /// Pairs looked at.
        pairs: usize,
    },
    /// The walk covers too little floor for the turn to be known.
    #[error("the walk covered only {0:.1} m: walk at least 2 m across the area both sensors see")]
    TooShort(f32),
}

/// The fewest pairs a walk must give (about two seconds of one body).
pub const MIN_PAIRS: usize = 200;
/// A pair within this of the fit agrees with it, metres (a joint guessed, or swapped left for
/// right, lies further).
pub const INLIER_M: f32 = 0.08;
/// The least share of pairs that must agree.
const MIN_INLIER_SHARE: f32 = 0.5;
/// The shortest walk that fixes the turn, metres.
pub const MIN_EXTENT_M: f32 = 2.0;
/// RANSAC rounds: with half the pairs good, two-pair samples are both good a quarter of the
/// time; 200 rounds miss with odds of 10⁻²⁵.
const ROUNDS: usize = 200;

/// The node's place that best fits `pairs`.
pub fn fit_walk(pairs: &[JointPair]) -> Result<WalkFit, WalkError> {
    if pairs.len() < MIN_PAIRS {
        return Err(WalkError::TooFewPairs(pairs.len()));
    }
    let all: Vec<usize> = (0..pairs.len()).collect();
    let mut best: Option<(usize, StageFromNode)> = None;
    let mut random = SplitMix(0x5eed_ca11_b4a7_e000 ^ pairs.len() as u64);
    for _ in 0..ROUNDS {
        let a = random.below(pairs.len());
        let b = random.below(pairs.len());
        // Two pairs fix a turn only when they lie apart on the floor.
        if floor(pairs[a].node_m).distance(floor(pairs[b].node_m)) < 0.3 {
            continue;
        }
        let Some(guess) = least_squares(pairs, &[a, b]) else {
            continue;
        };
        let agree = inliers(pairs, &all, &guess).len();
        if best.is_none_or(|(count, _)| agree > count) {
            best = Some((agree, guess));
        }
    }
    let Some((_, guess)) = best else {
        return Err(WalkError::TooShort(extent(pairs, &all)));
    };
    // Refined over every pair that agrees, twice (the set can change once the fit moves).
    let mut fit = guess;
    let mut chosen = inliers(pairs, &all, &fit);
    for _ in 0..2 {
        if let Some(refined) = least_squares(pairs, &chosen) {
            fit = refined;
        }
        chosen = inliers(pairs, &all, &fit);
    }
    let share = chosen.len() as f32 / pairs.len() as f32;
    if share < MIN_INLIER_SHARE {
        return Err(WalkError::NoAgreement {
            inliers: chosen.len(),
            pairs: pairs.len(),
        });
    }
    let extent_m = extent(pairs, &chosen);
    if extent_m < MIN_EXTENT_M {
        return Err(WalkError::TooShort(extent_m));
    }
    let squared: f32 = chosen
        .iter()
        .map(|&i| {
            fit.transform_point(pairs[i].node_m)
                .distance_squared(pairs[i].stage_m)
        })
        .sum();
    Ok(WalkFit {
        stage_from_node: fit,
        residual_mm: (squared / chosen.len() as f32).sqrt() * 1000.0,
        inliers: chosen.len(),
        pairs: pairs.len(),
        extent_m,
    })
}

/// A point's place on the floor (its height dropped).
fn floor(point: Vec3) -> glam::Vec2 {
    glam::Vec2::new(point.x, point.z)
}

/// The pairs of `among` that lie within [`INLIER_M`] of `fit`.
fn inliers(pairs: &[JointPair], among: &[usize], fit: &StageFromNode) -> Vec<usize> {
    among
        .iter()
        .copied()
        .filter(|&i| {
            fit.transform_point(pairs[i].node_m)
                .distance_squared(pairs[i].stage_m)
                < INLIER_M * INLIER_M
        })
        .collect()
}

/// The longer side of the chosen pairs' bounding box on the floor, metres.
fn extent(pairs: &[JointPair], chosen: &[usize]) -> f32 {
    let mut low = glam::Vec2::splat(f32::MAX);
    let mut high = glam::Vec2::splat(f32::MIN);
    for &i in chosen {
        let at = floor(pairs[i].stage_m);
        low = low.min(at);
        high = high.max(at);
    }
    let size = (high - low).max(glam::Vec2::ZERO);
    size.x.max(size.y)
}

/// The least-squares turn about +Y and shift taking the chosen pairs' node points to their
/// stage points (the 2-D Kabsch solution on the floor; the height a mean).
fn least_squares(pairs: &[JointPair], chosen: &[usize]) -> Option<StageFromNode> {
    if chosen.len() < 2 {
        return None;
    }
    let n = chosen.len() as f32;
    let node_mean = chosen.iter().map(|&i| pairs[i].node_m).sum::<Vec3>() / n;
    let stage_mean = chosen.iter().map(|&i| pairs[i].stage_m).sum::<Vec3>() / n;
    // A turn by yaw about +Y maps (x, z) to (x cos + z sin, −x sin + z cos): maximise
    // Σ stage · turned(node) over the yaw.
    let (mut along, mut across) = (0.0f64, 0.0f64);
    for &i in chosen {
        let p = pairs[i].node_m - node_mean;
        let q = pairs[i].stage_m - stage_mean;
        along += f64::from(p.x * q.x + p.z * q.z);
        across += f64::from(p.z * q.x - p.x * q.z);
    }
    if along.abs() + across.abs() < 1e-9 {
        return None;
    }
    let yaw_rad = across.atan2(along) as f32;
    let translation_m = stage_mean - Quat::from_rotation_y(yaw_rad) * node_mean;
    Some(StageFromNode {
        yaw_rad,
        translation_m,
    })
}

/// A small deterministic generator for the samples (SplitMix64): the same pairs give the same
/// fit.
struct SplitMix(u64);

impl SplitMix {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z % n as u64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walk of `seconds` at 30 frames/s, 25 joints a frame, around a figure of eight 4 m
    /// across: each joint's true place on the stage.
    fn walk(seconds: f32) -> Vec<Vec3> {
        let mut points = Vec::new();
        for frame in 0..(seconds * 30.0) as usize {
            let t = frame as f32 / 30.0;
            let centre = Vec3::new(2.0 * (0.3 * t).sin(), 0.0, 1.2 * (0.6 * t).sin() - 3.0);
            for joint in 0..25 {
                let height = 0.05 + 1.6 * joint as f32 / 24.0;
                let side = if joint % 2 == 0 { 0.2 } else { -0.2 };
                points.push(centre + Vec3::new(side, height, 0.05 * (joint % 3) as f32));
            }
        }
        points
    }

    /// A noise of about `scale` from a hash of `i` (deterministic).
    fn noise(i: usize, scale: f32) -> Vec3 {
        let mut random = SplitMix(i as u64);
        let mut unit = || random.below(20_001) as f32 / 10_000.0 - 1.0;
        Vec3::new(unit(), unit(), unit()) * scale
    }

    #[test]
    fn a_twenty_second_walk_places_a_node_within_2_cm_and_1_degree() {
        let truth = StageFromNode {
            yaw_rad: 143f32.to_radians(),
            translation_m: Vec3::new(3.1, 0.012, -2.4),
        };
        let node_from_stage = |stage: Vec3| {
            Quat::from_rotation_y(truth.yaw_rad).inverse() * (stage - truth.translation_m)
        };
        let pairs: Vec<JointPair> = walk(20.0)
            .into_iter()
            .enumerate()
            .map(|(i, stage)| {
                // Centimetre noise in each view; one pair in eight a joint swapped or guessed
                // 30 cm off.
                let mut node_m = node_from_stage(stage) + noise(i, 0.015);
                if i % 8 == 3 {
                    node_m += Vec3::new(0.3, 0.0, -0.1);
                }
                JointPair {
                    node_m,
                    stage_m: stage + noise(i + 1_000_000, 0.015),
                }
            })
            .collect();
        let fit = fit_walk(&pairs).unwrap();
        let yaw_error_deg = (fit.stage_from_node.yaw_rad - truth.yaw_rad)
            .to_degrees()
            .abs();
        // Where a point 5 m from the node lands, against where it should.
        let far = Vec3::new(0.0, 1.0, 5.0);
        let placed_error_m = fit
            .stage_from_node
            .transform_point(far)
            .distance(truth.transform_point(far));
        println!(
            "walk fit: yaw off by {yaw_error_deg:.3}°, a point 5 m out off by {:.1} mm, residual \
             {:.1} mm, {} of {} pairs, extent {:.1} m",
            placed_error_m * 1000.0,
            fit.residual_mm,
            fit.inliers,
            fit.pairs,
            fit.extent_m
        );
        assert!(yaw_error_deg < 1.0, "{yaw_error_deg}°");
        assert!(placed_error_m < 0.02, "{placed_error_m} m");
        assert!(
            (fit.stage_from_node.translation_m - truth.translation_m).length() < 0.02,
            "{:?}",
            fit.stage_from_node
        );
        // The swapped eighth is left out, the rest kept.
        let share = fit.inliers as f32 / fit.pairs as f32;
        assert!((0.85..0.9).contains(&share), "{share}");
        assert!(fit.residual_mm < 40.0, "{}", fit.residual_mm);
    }

    #[test]
    fn a_walk_that_cannot_place_a_node_says_why() {
        let few: Vec<JointPair> = walk(1.0)
            .into_iter()
            .take(100)
            .map(|p| JointPair {
                node_m: p,
                stage_m: p,
            })
            .collect();
        assert_eq!(fit_walk(&few), Err(WalkError::TooFewPairs(100)));
        // Standing on one spot: the turn is not known.
        let still: Vec<JointPair> = (0..600)
            .map(|i| {
                let p = Vec3::new(0.1 * (i % 5) as f32, 0.07 * (i % 25) as f32, 0.0);
                JointPair {
                    node_m: p,
                    stage_m: p,
                }
            })
            .collect();
        assert!(matches!(fit_walk(&still), Err(WalkError::TooShort(_))));
        // Two people, paired with each other's joints: no one place fits.
        let walked = walk(20.0);
        let crossed: Vec<JointPair> = walked
            .iter()
            .enumerate()
            .map(|(i, &p)| JointPair {
                node_m: p,
                stage_m: walked[(i * 7919) % walked.len()],
            })
            .collect();
        assert!(matches!(
            fit_walk(&crossed),
            Err(WalkError::NoAgreement { .. })
        ));
    }
}
