//! Bodies from several views, on the stage at one moment, made into one body per person: the
//! views' bodies associated (one global assignment per view, by where the hips are), then each
//! joint fused, weighted by how well each view sees it, with a view that disagrees by more than
//! [`OUTLIER_M`] left out. Pure.

use glam::Vec3;
use shared::{JointId, TrackingState};

use crate::track::assign::{FORBIDDEN, minimum_cost};

/// One joint as one view saw it, on the stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewJoint {
    /// Where, metres on the stage.
    pub position_m: Vec3,
    /// How sure the view's sensor is.
    pub state: TrackingState,
    /// How far the joint is from that sensor, metres (its depth noise grows with the square).
    pub distance_m: f32,
}

/// One body as one view saw it, on the stage.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewBody {
    /// Which view (node).
    pub view: usize,
    /// Where that view's sensor is on the stage.
    pub sensor_m: Vec3,
    /// Its joints, in [`JointId`] order.
    pub joints: [ViewJoint; JointId::COUNT],
}

/// One person, fused.
#[derive(Clone, Debug, PartialEq)]
pub struct FusedBody {
    /// Each joint: where, and tracked if a view that tracked it agreed, inferred if only
    /// guesses did, not tracked if no view had it.
    pub joints: [(Vec3, TrackingState); JointId::COUNT],
    /// The bodies fused (indices into the frame's list), one per view at most.
    pub members: Vec<usize>,
    /// The views whose left and right were swapped to agree (a Kinect seeing a back takes it
    /// for a front).
    pub mirrored: Vec<usize>,
}

/// Hips further apart than this are two people, metres.
pub const SAME_PERSON_M: f32 = 0.5;
/// A view's joint further than this from where the others agree is left out, metres.
pub const OUTLIER_M: f32 = 0.10;

/// How much a view's joint counts: its inverse variance, up to a constant. Depth noise grows
/// with the square of the distance (variance with the fourth power); a joint the sensor only
/// guessed counts a tenth of one it tracked.
pub fn joint_weight(joint: &ViewJoint) -> f32 {
    let state = match joint.state {
        TrackingState::Tracked => 1.0,
        TrackingState::Inferred => 0.1,
        TrackingState::NotTracked => return 0.0,
    };
    let d = joint.distance_m.max(1.0);
    state / (d * d * d * d)
}

/// The people in `bodies` (from every view): for each, the bodies that are them, one per view
/// at most. Views are taken in turn, each assigned at once to the people found so far by the
/// least total hip distance; a body that fits nobody within [`SAME_PERSON_M`] is a new person.
pub fn associate(bodies: &[ViewBody]) -> Vec<Vec<usize>> {
    let hips = |i: usize| bodies[i].joints[JointId::SpineBase.index()].position_m;
    let mut views: Vec<usize> = bodies.iter().map(|b| b.view).collect();
    views.sort_unstable();
    views.dedup();
    let mut people: Vec<Vec<usize>> = Vec::new();
    for view in views {
        let mine: Vec<usize> = (0..bodies.len())
            .filter(|&i| bodies[i].view == view)
            .collect();
        // Rows: this view's bodies; columns: the people so far, then one "someone new" each.
        let costs: Vec<Vec<f64>> = mine
            .iter()
            .enumerate()
            .map(|(row, &body)| {
                let mut costs: Vec<f64> = people
                    .iter()
                    .map(|person| {
                        let centre =
                            person.iter().map(|&i| hips(i)).sum::<Vec3>() / person.len() as f32;
                        let apart = hips(body).distance(centre);
                        if apart < SAME_PERSON_M {
                            f64::from(apart)
                        } else {
                            FORBIDDEN
                        }
                    })
                    .collect();
                costs.extend((0..mine.len()).map(|new| {
                    if new == row {
                        f64::from(SAME_PERSON_M)
                    } else {
                        FORBIDDEN
                    }
                }));
                costs
            })
            .collect();
        let existing = people.len();
        for (row, column) in minimum_cost(&costs).into_iter().enumerate() {
            if column < existing && costs[row][column] < FORBIDDEN {
                people[column].push(mine[row]);
            } else {
                people.push(vec![mine[row]]);
            }
        }
    }
    people
}

/// How far apart two bodies' joints lie, summed over the joints both have, with one of them
/// mirrored or not.
fn disagreement(a: &ViewBody, b: &ViewBody, mirror_b: bool) -> f32 {
    JointId::ALL
        .into_iter()
        .filter_map(|joint| {
            let other = if mirror_b { joint.mirrored() } else { joint };
            let (ja, jb) = (&a.joints[joint.index()], &b.joints[other.index()]);
            (ja.state != TrackingState::NotTracked && jb.state != TrackingState::NotTracked)
                .then(|| ja.position_m.distance(jb.position_m))
        })
        .sum()
}

/// A view that sees a body from behind counts this much (a Kinect fits a front to a back).
const FROM_BEHIND: f32 = 0.3;

/// Which way a person faces on the floor, from their feet (each foot points forward from its
/// ankle, whichever side a view calls it), over every view; `None` when no view has the feet.
fn facing(bodies: &[ViewBody], members: &[usize]) -> Option<Vec3> {
    let mut sum = Vec3::ZERO;
    for &i in members {
        for (ankle, foot) in [
            (JointId::AnkleLeft, JointId::FootLeft),
            (JointId::AnkleRight, JointId::FootRight),
        ] {
            let (a, f) = (
                &bodies[i].joints[ankle.index()],
                &bodies[i].joints[foot.index()],
            );
            let weight = joint_weight(a).min(joint_weight(f));
            sum += (f.position_m - a.position_m) * Vec3::new(1.0, 0.0, 1.0) * weight;
        }
    }
    sum.try_normalize()
}

/// Whether a view's left and right are the person's: its left hip on the person's left of
/// `forward`; without a facing, as the body that counts most has them.
fn labelled_as_person(body: &ViewBody, forward: Option<Vec3>, lead: &ViewBody) -> bool {
    match forward {
        Some(forward) => {
            let left = Vec3::Y.cross(forward);
            let hips = body.joints[JointId::HipLeft.index()].position_m
                - body.joints[JointId::HipRight.index()].position_m;
            hips.dot(left) >= 0.0
        }
        None => disagreement(lead, body, false) <= disagreement(lead, body, true),
    }
}

/// The bodies of one person (`members`, indices into `bodies`) fused joint by joint. Which way
/// the person faces comes from the feet; a view whose left and right do not fit it is swapped,
/// and a view from behind counts [`FROM_BEHIND`] as much.
pub fn fuse(bodies: &[ViewBody], members: &[usize]) -> FusedBody {
    let total = |i: usize| bodies[i].joints.iter().map(joint_weight).sum::<f32>();
    let lead = members
        .iter()
        .copied()
        .max_by(|&a, &b| total(a).total_cmp(&total(b)))
        .unwrap_or(0);
    let forward = facing(bodies, members);
    let mut mirrored = Vec::new();
    let oriented: Vec<(usize, bool, f32)> = members
        .iter()
        .map(|&i| {
            let body = &bodies[i];
            let swap = !labelled_as_person(body, forward, &bodies[lead]);
            if swap {
                mirrored.push(body.view);
            }
            let hips = body.joints[JointId::SpineBase.index()].position_m;
            let behind = forward.is_some_and(|f| f.dot(body.sensor_m - hips) < 0.0);
            (i, swap, if behind { FROM_BEHIND } else { 1.0 })
        })
        .collect();
    let joints = JointId::ALL.map(|joint| {
        let candidates: Vec<(ViewJoint, f32)> = oriented
            .iter()
            .map(|&(i, swap, angle)| {
                let source = if swap { joint.mirrored() } else { joint };
                let seen = bodies[i].joints[source.index()];
                (seen, joint_weight(&seen) * angle)
            })
            .filter(|(_, weight)| *weight > 0.0)
            .collect();
        fuse_joint(&candidates)
    });
    FusedBody {
        joints,
        members: members.to_vec(),
        mirrored,
    }
}

/// One joint from its views' candidates: the candidates within [`OUTLIER_M`] of one another
/// that count most together (a density cluster of that radius, as DBSCAN would find it), and
/// their weighted mean. Of two that disagree, the one that counts more is kept.
fn fuse_joint(candidates: &[(ViewJoint, f32)]) -> (Vec3, TrackingState) {
    let near = |i: usize| -> Vec<usize> {
        (0..candidates.len())
            .filter(|&j| {
                candidates[i]
                    .0
                    .position_m
                    .distance(candidates[j].0.position_m)
                    <= OUTLIER_M
            })
            .collect()
    };
    let weight_of = |members: &[usize]| members.iter().map(|&j| candidates[j].1).sum::<f32>();
    let Some(kept) = (0..candidates.len())
        .map(near)
        .max_by(|a, b| weight_of(a).total_cmp(&weight_of(b)))
    else {
        return (Vec3::ZERO, TrackingState::NotTracked);
    };
    let weight = weight_of(&kept);
    if weight <= 0.0 {
        return (Vec3::ZERO, TrackingState::NotTracked);
    }
    let position_m = kept
        .iter()
        .map(|&j| candidates[j].0.position_m * candidates[j].1)
        .sum::<Vec3>()
        / weight;
    let state = if kept
        .iter()
        .any(|&j| candidates[j].0.state == TrackingState::Tracked)
    {
        TrackingState::Tracked
    } else {
        TrackingState::Inferred
    };
    (position_m, state)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(view: usize, at: Vec3, distance_m: f32) -> ViewBody {
        let joints = JointId::ALL.map(|joint| {
            // Left joints to +X, right to −X: a mirror swaps them.
            let side = match joint.mirrored() == joint {
                true => 0.0,
                false if format!("{joint:?}").contains("Left") => 0.2,
                false => -0.2,
            };
            ViewJoint {
                position_m: at + Vec3::new(side, 0.05 * joint.index() as f32, 0.0),
                state: TrackingState::Tracked,
                distance_m,
            }
        });
        ViewBody {
            view,
            sensor_m: at + Vec3::new(0.0, 0.0, distance_m),
            joints,
        }
    }

    #[test]
    fn one_person_seen_by_two_views_is_one_body_and_two_apart_are_two() {
        let bodies = vec![
            body(0, Vec3::new(0.0, 0.0, -3.0), 2.0),
            body(0, Vec3::new(2.0, 0.0, -3.0), 2.0),
            body(1, Vec3::new(2.05, 0.0, -3.02), 3.0),
            body(1, Vec3::new(0.1, 0.0, -2.95), 3.0),
            body(2, Vec3::new(-3.0, 0.0, -2.0), 1.0),
        ];
        let mut people = associate(&bodies);
        for person in &mut people {
            person.sort_unstable();
        }
        people.sort();
        assert_eq!(people, vec![vec![0, 3], vec![1, 2], vec![4]]);
    }

    #[test]
    fn joints_are_weighted_by_distance_and_an_outlier_or_a_mirror_is_undone() {
        let near = body(0, Vec3::new(0.0, 0.0, -3.0), 1.0);
        let mut far = body(1, Vec3::new(0.04, 0.0, -3.0), 2.0);
        // The far view guessed the right hand 40 cm off, and sees the back: left and right
        // swapped.
        far.joints[JointId::HandRight.index()].position_m.y += 0.4;
        let swapped = JointId::ALL.map(|joint| far.joints[joint.mirrored().index()]);
        far.joints = swapped;
        let third = body(2, Vec3::new(-0.02, 0.0, -3.0), 2.0);
        let bodies = vec![near.clone(), far, third];
        let fused = fuse(&bodies, &[0, 1, 2]);
        assert_eq!(fused.mirrored, vec![1]);
        let hips = fused.joints[JointId::SpineBase.index()].0;
        // Weights 1 : 1/16 : 1/16 → the near view counts most.
        let expected_x = (0.0 + 0.04 / 16.0 - 0.02 / 16.0) / (1.0 + 2.0 / 16.0);
        assert!((hips.x - expected_x).abs() < 1e-4, "{hips}");
        let hand = fused.joints[JointId::HandRight.index()].0;
        let near_hand = near.joints[JointId::HandRight.index()].position_m;
        assert!(
            hand.distance(near_hand) < 0.01,
            "the guessed hand left out: {hand} against {near_hand}"
        );
        assert!(
            fused
                .joints
                .iter()
                .all(|(_, state)| *state == TrackingState::Tracked)
        );
    }
}
