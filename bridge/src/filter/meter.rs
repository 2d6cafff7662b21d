//! The live jitter and lag readout of the dashboard: the filter's input and output compared on
//! the running show, with no ground truth.
//!
//! Jitter is the RMS of each joint's second difference (what the eye sees as shaking: a steady
//! walk has none). Lag is how far the output trails the input along the direction of motion,
//! divided by the speed, for joints moving faster than 0.3 m/s.

use glam::Vec3;
use shared::protocol::FilterReadout;
use shared::{JointId, SLOT_COUNT, TrackingState};

use crate::source::RawJoint;

/// Below this speed a joint's lag is not measured: the trailing distance is then mostly noise.
const MIN_SPEED_M_S: f32 = 0.3;

#[derive(Clone, Debug, Default)]
struct Trail {
    tracking_id: u64,
    /// The last two input and output positions and the last time, per joint.
    raw: [[Vec3; 2]; JointId::COUNT],
    filtered: [[Vec3; 2]; JointId::COUNT],
    frames: u32,
    last_time_micros: u64,
}

/// Sums over the frames since the last readout.
#[derive(Clone, Debug, Default)]
pub struct FilterMeter {
    trails: [Option<Trail>; SLOT_COUNT],
    raw_sq_sum_m2: f64,
    filtered_sq_sum_m2: f64,
    samples: u64,
    lag_sum_s: f64,
    lag_samples: u64,
}

impl FilterMeter {
    /// Adds one slot's frame: the joints before and after the filter.
    pub fn observe(
        &mut self,
        slot: usize,
        tracking_id: u64,
        raw: &[RawJoint; JointId::COUNT],
        filtered: &[RawJoint; JointId::COUNT],
        time_micros: u64,
    ) {
        let Some(entry) = self.trails.get_mut(slot) else {
            return;
        };
        let trail = match entry {
            Some(trail)
                if trail.tracking_id == tracking_id
                    && time_micros.saturating_sub(trail.last_time_micros) < 100_000 =>
            {
                trail
            }
            // A new performer or a gap: start the trail again.
            _ => entry.insert(Trail {
                tracking_id,
                ..Trail::default()
            }),
        };
        let dt_s = time_micros.saturating_sub(trail.last_time_micros) as f32 * 1e-6;
        for i in 0..JointId::COUNT {
            let (r, f) = (raw[i].position_m, filtered[i].position_m);
            if trail.frames >= 2 && raw[i].state == TrackingState::Tracked {
                let [r1, r0] = trail.raw[i];
                let [f1, f0] = trail.filtered[i];
                self.raw_sq_sum_m2 += f64::from((r - 2.0 * r1 + r0).length_squared());
                self.filtered_sq_sum_m2 += f64::from((f - 2.0 * f1 + f0).length_squared());
                self.samples += 1;
                let velocity = (r - r0) / (2.0 * dt_s.max(1e-3));
                let speed = velocity.length();
                if speed > MIN_SPEED_M_S {
                    let behind_m = (r - f).dot(velocity / speed);
                    self.lag_sum_s += f64::from(behind_m / speed);
                    self.lag_samples += 1;
                }
            }
            trail.raw[i] = [r, trail.raw[i][0]];
            trail.filtered[i] = [f, trail.filtered[i][0]];
        }
        trail.frames = trail.frames.saturating_add(1);
        trail.last_time_micros = time_micros;
    }

    /// The figures since the last call, then starts over; `None` when nothing was tracked.
    pub fn take_readout(&mut self) -> Option<FilterReadout> {
        let readout = (self.samples > 0).then(|| {
            let n = self.samples as f64;
            FilterReadout {
                raw_jitter_mm: ((self.raw_sq_sum_m2 / n).sqrt() * 1e3) as f32,
                jitter_mm: ((self.filtered_sq_sum_m2 / n).sqrt() * 1e3) as f32,
                lag_ms: if self.lag_samples > 0 {
                    (self.lag_sum_s / self.lag_samples as f64 * 1e3) as f32
                } else {
                    0.0
                },
            }
        });
        let trails = std::mem::take(&mut self.trails);
        *self = Self {
            trails,
            ..Self::default()
        };
        readout
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(x: f32) -> [RawJoint; JointId::COUNT] {
        [RawJoint {
            position_m: Vec3::new(x, 1.0, -2.0),
            orientation: None,
            state: TrackingState::Tracked,
        }; JointId::COUNT]
    }

    #[test]
    fn a_delayed_copy_reads_as_its_delay_and_noise_as_jitter() {
        let mut meter = FilterMeter::default();
        // 1 m/s walk; the "filter" is the input 2 frames (66.7 ms) late.
        let dt = 1.0 / 30.0;
        for frame in 0..60u64 {
            let x = frame as f32 * dt;
            let late = (frame.saturating_sub(2)) as f32 * dt;
            let time = frame * 33_333;
            meter.observe(0, 1, &body(x), &body(late), time);
        }
        let readout = meter.take_readout().expect("measured");
        assert!((readout.lag_ms - 66.7).abs() < 2.0, "{readout:?}");
        assert!(readout.raw_jitter_mm < 0.01, "a steady walk has no jitter");

        // A joint shaking ±2 mm, filtered to stillness.
        for frame in 0..60u64 {
            let shake = if frame % 2 == 0 { 0.002 } else { -0.002 };
            meter.observe(0, 1, &body(shake), &body(0.0), 5_000_000 + frame * 33_333);
        }
        let readout = meter.take_readout().expect("measured");
        assert!((readout.raw_jitter_mm - 8.0).abs() < 0.5, "{readout:?}");
        assert!(readout.jitter_mm < 0.01);
        assert_eq!(meter.take_readout(), None, "the sums start over");
    }
}
