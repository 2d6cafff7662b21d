//! A multi-view simulator: virtual sensors around the stage, each with its own place, field of
//! view and range, depth noise growing with the square of the distance (as on time-of-flight
//! sensors), its own clock offset and jitter, and dropped frames; seeing the demo's ground truth.
//! For the fusion's tests and figures: it knows where each sensor really is, which the code it
//! checks must find out.
//!
//! A sensor here reports its view already levelled by its floor (the floor step is the bridge's
//! existing `calibrate`, tested on its own); what is left to find is its turn and place on the
//! stage.

use glam::{Quat, Vec3};
use shared::JointId;

use crate::fusion::pairs::WalkerSample;
use crate::fusion::walk::StageFromNode;

/// One virtual sensor.
#[derive(Clone, Debug)]
pub struct VirtualSensor {
    /// Where it truly is: its levelled space on the stage.
    pub stage_from_node: StageFromNode,
    /// Half its horizontal field of view, degrees (a Kinect v2: 35).
    pub half_fov_deg: f32,
    /// The farthest it tracks, metres (a Kinect v2: 4.5).
    pub range_m: f32,
    /// Depth noise at 1 m, metres; it grows with the square of the distance.
    pub noise_at_1m_m: f32,
    /// How far its clock is behind the stage's, microseconds.
    pub clock_behind_micros: i64,
    /// One frame in this many is dropped.
    pub drop_every: u64,
    /// Seeds its noise.
    pub seed: u64,
}

impl VirtualSensor {
    /// What the sensor reports of a body whose true joints are `joints_in_stage` at stage time
    /// `t_micros` (frame `frame`): the joints it can see in its levelled space, on its own
    /// clock; `None` when the frame is dropped or the body is out of its view.
    pub fn observe(
        &self,
        frame: u64,
        t_micros: i64,
        joints_in_stage: &[Vec3; JointId::COUNT],
    ) -> Option<WalkerSample> {
        if self.drop_every > 0 && frame % self.drop_every == self.seed % self.drop_every {
            return None;
        }
        let node_from_stage = Quat::from_rotation_y(self.stage_from_node.yaw_rad).inverse();
        let in_node =
            joints_in_stage.map(|p| node_from_stage * (p - self.stage_from_node.translation_m));
        let hips = in_node[JointId::SpineBase.index()];
        let ahead = hips.z;
        let in_view = ahead > 0.5
            && ahead < self.range_m
            && hips.x.abs() < ahead * self.half_fov_deg.to_radians().tan();
        if !in_view {
            return None;
        }
        let mut joints = [None; JointId::COUNT];
        for (joint, at) in in_node.iter().enumerate() {
            let distance = at.length();
            let sigma = self.noise_at_1m_m * distance * distance;
            let noise = hash_noise(self.seed, frame, joint as u64);
            // Most of it along the line of sight (depth), a third across.
            let along = at.normalize_or_zero();
            let noisy =
                *at + along * noise.x * sigma + Vec3::new(0.0, noise.y, noise.z) * sigma / 3.0;
            joints[joint] = Some(noisy);
        }
        // The sensor's own clock, with a few milliseconds of jitter.
        let jitter = (hash_noise(self.seed ^ 0xc10c, frame, 0).x * 3000.0) as i64;
        Some(WalkerSample {
            t_micros: t_micros - self.clock_behind_micros + jitter,
            joints,
        })
    }
}

/// Half a body's width, for who hides whom, metres (the demo's sensor uses the same).
const HALF_WIDTH_M: f32 = 0.25;

/// Whether `joint` is on an arm or a leg below the shoulder or hip.
fn is_limb(joint: JointId) -> bool {
    !matches!(
        joint,
        JointId::SpineBase
            | JointId::SpineMid
            | JointId::Neck
            | JointId::Head
            | JointId::ShoulderLeft
            | JointId::ShoulderRight
            | JointId::HipLeft
            | JointId::HipRight
            | JointId::SpineShoulder
    )
}

/// Whether `joint` is a hand's or a foot's.
fn is_extremity(joint: JointId) -> bool {
    matches!(
        joint,
        JointId::HandLeft
            | JointId::HandRight
            | JointId::HandTipLeft
            | JointId::HandTipRight
            | JointId::ThumbLeft
            | JointId::ThumbRight
            | JointId::FootLeft
            | JointId::FootRight
    )
}

impl VirtualSensor {
    /// Where the sensor is on the stage.
    pub fn position_m(&self) -> Vec3 {
        self.stage_from_node.translation_m
    }

    /// Whether a point on the stage is in the sensor's view (its floor position: range and
    /// field of view).
    pub fn sees_floor(&self, stage_m: Vec3) -> bool {
        let node = Quat::from_rotation_y(self.stage_from_node.yaw_rad).inverse()
            * (stage_m - self.stage_from_node.translation_m);
        node.z > 0.5
            && node.z < self.range_m
            && node.x.abs() < node.z * self.half_fov_deg.to_radians().tan()
    }

    /// What the sensor makes of everyone on the stage at `frame` (each performer's number, true
    /// joints and facing, as `DemoScene::everyone_at` gives them), already placed on the stage
    /// by its true place: each body it reports, with whose it is. Nearer people hide those
    /// behind (limbs guessed, then everything, then the body lost); a body seen from behind
    /// comes with left and right swapped, as a Kinect takes a back for a front.
    pub fn observe_crowd(
        &self,
        frame: u64,
        everyone: &[(usize, [Vec3; JointId::COUNT], f32)],
        view: usize,
    ) -> Vec<(usize, crate::fusion::fuse::ViewBody)> {
        use crate::fusion::fuse::{ViewBody, ViewJoint};
        use shared::TrackingState;
        if self.drop_every > 0 && frame % self.drop_every == self.seed % self.drop_every {
            return Vec::new();
        }
        let node_from_stage = Quat::from_rotation_y(self.stage_from_node.yaw_rad).inverse();
        let to_node = |p: Vec3| node_from_stage * (p - self.stage_from_node.translation_m);
        let half_fov_tan = self.half_fov_deg.to_radians().tan();
        let hips: Vec<Vec3> = everyone
            .iter()
            .map(|(_, joints, _)| to_node(joints[JointId::SpineBase.index()]))
            .collect();
        let in_view = |h: Vec3| h.z > 0.5 && h.z < self.range_m && h.x.abs() < h.z * half_fov_tan;
        let mut seen = Vec::new();
        for (i, (performer, joints, yaw)) in everyone.iter().enumerate() {
            let me = hips[i];
            if !in_view(me) {
                continue;
            }
            let occlusion = hips
                .iter()
                .enumerate()
                .filter(|(j, other)| *j != i && in_view(**other) && other.z < me.z - 0.2)
                .map(|(_, other)| {
                    let apart = (me.x / me.z - other.x / other.z).abs();
                    let reach = HALF_WIDTH_M / other.z + HALF_WIDTH_M / me.z;
                    (1.0 - apart / reach).clamp(0.0, 1.0)
                })
                .fold(0.0, f32::max);
            if occlusion >= 0.65 {
                continue;
            }
            let facing = Vec3::new(yaw.sin(), 0.0, yaw.cos());
            let to_sensor = self.position_m() - joints[JointId::SpineBase.index()];
            let from_behind = facing.dot(to_sensor.normalize_or_zero()) < -0.3;
            let body_joints = JointId::ALL.map(|joint| {
                let source = if from_behind { joint.mirrored() } else { joint };
                let at = to_node(joints[source.index()]);
                let guessed = occlusion >= 0.45
                    || (occlusion >= 0.2 && is_limb(joint))
                    || (from_behind && is_extremity(joint));
                let distance = at.length();
                let sigma =
                    self.noise_at_1m_m * distance * distance + if guessed { 0.05 } else { 0.0 };
                let noise = hash_noise(self.seed ^ *performer as u64, frame, joint as u64);
                let along = at.normalize_or_zero();
                let noisy =
                    at + along * noise.x * sigma + Vec3::new(0.0, noise.y, noise.z) * sigma / 3.0;
                ViewJoint {
                    position_m: self.stage_from_node.transform_point(noisy),
                    state: if guessed {
                        TrackingState::Inferred
                    } else {
                        TrackingState::Tracked
                    },
                    distance_m: distance,
                }
            });
            seen.push((
                *performer,
                ViewBody {
                    view,
                    sensor_m: self.position_m(),
                    joints: body_joints,
                },
            ));
        }
        seen
    }
}

/// A deterministic noise in [−1, 1]³ from (seed, frame, joint).
fn hash_noise(seed: u64, frame: u64, joint: u64) -> Vec3 {
    let mut state = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(frame.wrapping_mul(0xbf58_476d_1ce4_e5b9))
        .wrapping_add(joint.wrapping_mul(0x94d0_49bb_1331_11eb));
    let mut unit = || {
        state ^= state >> 33;
        state = state.wrapping_mul(0xff51_afd7_ed55_8ccd);
        state ^= state >> 33;
        (state >> 11) as f32 / (1u64 << 53) as f32 * 2.0 - 1.0
    };
    Vec3::new(unit(), unit(), unit())
}

/// Every sample `sensor` gives of the demo's calibration walk, 30 frames a second.
pub fn observe_walk(sensor: &VirtualSensor) -> Vec<WalkerSample> {
    let frames = (crate::source::demo::CALIBRATION_WALK_S * 30.0) as u64;
    (0..frames)
        .filter_map(|frame| {
            let t_micros = (frame as i64) * 1_000_000 / 30;
            let truth = crate::source::demo::DemoScene::calibration_walk(t_micros as f32 / 1e6);
            sensor.observe(frame, t_micros, &truth)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fusion::pairs::pair_walk;
    use crate::fusion::walk::fit_walk;

    /// Two Kinect-like sensors 7 m apart at the sides of the stage's front, each turned
    /// towards the middle upstage: their views meet over about 2 m across the middle.
    fn two_sensors() -> (VirtualSensor, VirtualSensor) {
        let sensor = |yaw_deg: f32, x: f32, z: f32, clock_behind_micros, seed| VirtualSensor {
            stage_from_node: StageFromNode {
                yaw_rad: yaw_deg.to_radians(),
                translation_m: Vec3::new(x, 0.0, z),
            },
            half_fov_deg: 35.0,
            range_m: 4.5,
            noise_at_1m_m: 0.002,
            clock_behind_micros,
            drop_every: 17,
            seed,
        };
        (
            // Stage left, looking towards (0.8, −0.6) on the floor.
            sensor(126.9, -3.5, -1.0, 0, 1),
            // Stage right, looking towards (−0.8, −0.6), its clock 180 ms behind.
            sensor(-126.9, 3.5, -1.2, 180_000, 2),
        )
    }

    #[test]
    fn a_simulated_walk_places_the_second_sensor_within_2_cm_and_1_degree() {
        let (reference, node) = two_sensors();
        // The reference's view on the stage (it is placed already).
        let on_stage: Vec<WalkerSample> = observe_walk(&reference)
            .into_iter()
            .map(|sample| WalkerSample {
                joints: sample
                    .joints
                    .map(|j| j.map(|p| reference.stage_from_node.transform_point(p))),
                ..sample
            })
            .collect();
        let seen = observe_walk(&node);
        // The clock offset as the node link measures it (to within a millisecond).
        let pairs = pair_walk(&on_stage, &seen, node.clock_behind_micros + 700);
        let fit = fit_walk(&pairs).expect("a fit");
        let truth = node.stage_from_node;
        let yaw_error_deg = (fit.stage_from_node.yaw_rad - truth.yaw_rad)
            .to_degrees()
            .abs();
        let far = Vec3::new(0.0, 1.0, 4.0);
        let error_4m_mm = fit
            .stage_from_node
            .transform_point(far)
            .distance(truth.transform_point(far))
            * 1000.0;
        println!(
            "simulated walk (20 s, two sensors 7 m apart, noise 2 mm at 1 m growing with the \
             square of the distance, 180 ms clock offset): {} samples and {} in view, {} pairs, \
             {} agree; yaw off by {yaw_error_deg:.2}°, a point 4 m out off by {error_4m_mm:.1} \
             mm, residual {:.1} mm",
            on_stage.len(),
            seen.len(),
            fit.pairs,
            fit.inliers,
            fit.residual_mm
        );
        assert!(yaw_error_deg < 1.0, "{yaw_error_deg}°");
        assert!(error_4m_mm < 20.0, "{error_4m_mm} mm");
        // Without the clock offset, the walker is a step out: the fit is worse or refused.
        let unpaired = pair_walk(&on_stage, &seen, 0);
        let wrong = fit_walk(&unpaired);
        assert!(
            wrong
                .as_ref()
                .map_or(true, |w| w.residual_mm > fit.residual_mm * 1.5),
            "{wrong:?}"
        );
    }

    /// The demo's front sensor and one at each side of the stage, looking across it.
    fn three_sensors() -> Vec<VirtualSensor> {
        let sensor = |yaw_deg: f32, x: f32, z: f32, seed| VirtualSensor {
            stage_from_node: StageFromNode {
                yaw_rad: yaw_deg.to_radians(),
                translation_m: Vec3::new(x, 0.0, z),
            },
            half_fov_deg: 35.0,
            range_m: 4.5,
            noise_at_1m_m: 0.003,
            clock_behind_micros: 0,
            drop_every: 23,
            seed,
        };
        vec![
            sensor(180.0, 0.0, 0.0, 11),
            sensor(90.0, -5.0, -3.0, 12),
            sensor(-90.0, 5.0, -3.0, 13),
        ]
    }

    #[test]
    fn three_views_of_the_show_are_one_body_each_and_closer_to_the_truth_than_any_one() {
        use crate::fusion::fuse::{associate, fuse};
        use crate::source::demo::{DemoScene, loop_frames};
        use shared::TrackingState;
        let scene = DemoScene::new(1);
        let sensors = three_sensors();
        // Per sensor: error sum and count over joints it tracked that another view tracked too;
        // the fused error over the same joints.
        let mut single = vec![(0.0f64, 0u64); sensors.len()];
        let mut fused_on = vec![(0.0f64, 0u64); sensors.len()];
        // The same, only where the view saw the person's front (no swap to undo).
        let mut single_front = vec![(0.0f64, 0u64); sensors.len()];
        let mut fused_front = vec![(0.0f64, 0u64); sensors.len()];
        let (mut people_frames, mut doubled) = (0u64, 0u64);
        for frame in (0..loop_frames()).step_by(2) {
            let everyone = scene.everyone_at(frame);
            let mut bodies = Vec::new();
            let mut whose = Vec::new();
            for (view, sensor) in sensors.iter().enumerate() {
                for (performer, body) in sensor.observe_crowd(frame, &everyone, view) {
                    whose.push(performer);
                    bodies.push(body);
                }
            }
            let people = associate(&bodies);
            let mut seen: Vec<usize> = whose.clone();
            seen.sort_unstable();
            seen.dedup();
            people_frames += seen.len() as u64;
            doubled += people.len().saturating_sub(seen.len()) as u64;
            for members in &people {
                let fused = fuse(&bodies, members);
                // The person the fused body is: most of its members' performer.
                let performer = whose[members[0]];
                let (_, truth, yaw) = &everyone[performer];
                let facing = Vec3::new(yaw.sin(), 0.0, yaw.cos());
                for joint in JointId::ALL {
                    let j = joint.index();
                    let trackers: Vec<usize> = members
                        .iter()
                        .copied()
                        .filter(|&m| whose[m] == performer)
                        .filter(|&m| bodies[m].joints[j].state == TrackingState::Tracked)
                        .collect();
                    if trackers.len() < 2 {
                        continue;
                    }
                    let fused_error = f64::from(fused.joints[j].0.distance(truth[j]));
                    for &m in &trackers {
                        let view = bodies[m].view;
                        let error = f64::from(bodies[m].joints[j].position_m.distance(truth[j]));
                        single[view].0 += error;
                        single[view].1 += 1;
                        fused_on[view].0 += fused_error;
                        fused_on[view].1 += 1;
                        let to_sensor = bodies[m].sensor_m - truth[JointId::SpineBase.index()];
                        if facing.dot(to_sensor.normalize_or_zero()) >= -0.3 {
                            single_front[view].0 += error;
                            single_front[view].1 += 1;
                            fused_front[view].0 += fused_error;
                            fused_front[view].1 += 1;
                        }
                    }
                }
            }
        }
        let mean = |(sum, n): (f64, u64)| {
            if n == 0 {
                f64::NAN
            } else {
                sum / n as f64 * 1000.0
            }
        };
        let ratios: Vec<f64> = (0..sensors.len())
            .map(|s| mean(single[s]) / mean(fused_on[s]))
            .collect();
        let front_ratios: Vec<f64> = (0..sensors.len())
            .map(|s| mean(single_front[s]) / mean(fused_front[s]))
            .collect();
        println!(
            "  where the view saw the front: single {:.1} / {:.1} / {:.1} mm, fused {:.1} / \
             {:.1} / {:.1} mm (ratios {:.2} / {:.2} / {:.2})",
            mean(single_front[0]),
            mean(single_front[1]),
            mean(single_front[2]),
            mean(fused_front[0]),
            mean(fused_front[1]),
            mean(fused_front[2]),
            front_ratios[0],
            front_ratios[1],
            front_ratios[2],
        );
        // Stage covered: a 0.25 m grid over the demo's stage (7.2 × 3.5 m) seen by a sensor.
        let (mut by_front, mut by_any, mut cells) = (0u32, 0u32, 0u32);
        for ix in 0..=28 {
            for iz in 0..=14 {
                let at = Vec3::new(-3.5 + 0.25 * ix as f32, 0.0, -1.5 - 0.25 * iz as f32);
                cells += 1;
                by_front += u32::from(sensors[0].sees_floor(at));
                by_any += u32::from(sensors.iter().any(|s| s.sees_floor(at)));
            }
        }
        println!(
            "three views of the show demo: single views {:.1} / {:.1} / {:.1} mm, fused on the \
             same joints {:.1} / {:.1} / {:.1} mm (ratios {:.2} / {:.2} / {:.2}); {doubled} \
             extra bodies in {people_frames} person-frames; stage covered {:.0} % by the front \
             sensor, {:.0} % by the three",
            mean(single[0]),
            mean(single[1]),
            mean(single[2]),
            mean(fused_on[0]),
            mean(fused_on[1]),
            mean(fused_on[2]),
            ratios[0],
            ratios[1],
            ratios[2],
            100.0 * f64::from(by_front) / f64::from(cells),
            100.0 * f64::from(by_any) / f64::from(cells),
        );
        assert!(
            doubled * 100 < people_frames,
            "{doubled} extra bodies in {people_frames}"
        );
        let best = ratios.iter().copied().fold(f64::MAX, f64::min);
        assert!(
            best >= 1.5,
            "the fused joints are only {best:.2}× better than the best view"
        );
        assert!(by_any > by_front);
    }
}
