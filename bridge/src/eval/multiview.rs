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
}
