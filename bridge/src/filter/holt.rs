//! Holt double exponential smoothing as the Kinect SDK's joint filter does it: a soft deadband
//! for jitter, level + trend, prediction, and a clamp to the raw data. Frame based: it assumes a
//! steady 30 Hz.

use glam::Vec3;
use shared::filter::HoltParams;

/// One joint's Holt state.
#[derive(Clone, Debug, Default)]
pub struct Holt {
    frames: u32,
    raw_previous: Vec3,
    level: Vec3,
    trend: Vec3,
}

impl Holt {
    /// Filters one sample; `softness` ≥ 1 widens the jitter and deviation radii (Inferred joints).
    pub fn apply(&mut self, raw: Vec3, params: &HoltParams, softness: f32) -> Vec3 {
        let jitter_radius = (params.jitter_radius_m * softness).max(1e-4);
        let max_deviation = params.max_deviation_radius_m * softness;
        let (level, trend) = match self.frames {
            0 => (raw, Vec3::ZERO),
            1 => {
                let level = (raw + self.raw_previous) * 0.5;
                let trend = (level - self.level) * params.correction
                    + self.trend * (1.0 - params.correction);
                (level, trend)
            }
            _ => {
                let distance = raw.distance(self.level);
                let de_jittered = if distance <= jitter_radius {
                    self.level + (raw - self.level) * (distance / jitter_radius)
                } else {
                    raw
                };
                let level = de_jittered * (1.0 - params.smoothing)
                    + (self.level + self.trend) * params.smoothing;
                let trend = (level - self.level) * params.correction
                    + self.trend * (1.0 - params.correction);
                (level, trend)
            }
        };
        self.frames = self.frames.saturating_add(1);
        self.raw_previous = raw;
        self.level = level;
        self.trend = trend;
        let predicted = level + trend * params.prediction;
        let deviation = predicted.distance(raw);
        if deviation > max_deviation && deviation > 0.0 {
            raw + (predicted - raw) * (max_deviation / deviation)
        } else {
            predicted
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_a_ramp_and_stays_near_the_data() {
        let params = HoltParams::default();
        let mut filter = Holt::default();
        let mut out = Vec3::ZERO;
        for i in 0..60 {
            let raw = Vec3::new(i as f32 * 0.033, 1.0, 0.0);
            out = filter.apply(raw, &params, 1.0);
            assert!(out.distance(raw) <= params.max_deviation_radius_m + 1e-5);
        }
        // On a ramp the trend removes the lag almost completely.
        assert!((out.x - 59.0 * 0.033).abs() < 0.02, "{out}");
    }
}
