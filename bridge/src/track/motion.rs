//! Where a hidden performer should be now: their recent path on the floor, a velocity fitted to
//! it, and a prediction whose uncertainty grows the longer they are gone.

use glam::Vec3;

/// Samples kept of a performer's path (half a second at 30 Hz).
const SAMPLES: usize = 16;
/// The velocity is fitted to the samples this recent, seconds.
const FIT_WINDOW_S: f32 = 0.6;
/// Fewer samples than this give no velocity (a body just found).
const MIN_FIT_SAMPLES: usize = 5;
/// No one walks faster than this on a stage; a faster fit is noise, m/s.
const MAX_SPEED_M_S: f32 = 2.5;
/// People hidden behind someone walk on, then stop or turn: extrapolate this long at most, s.
const MAX_EXTRAPOLATION_S: f32 = 3.0;
/// Uncertainty of a prediction: this much at once, metres...
const UNCERTAINTY_BASE_M: f32 = 0.3;
/// ...plus this much for every second hidden, m/s.
const UNCERTAINTY_GROWTH_M_S: f32 = 0.6;

/// A performer's recent positions on the floor (y = 0), stage space.
#[derive(Clone, Copy, Debug, Default)]
pub struct FloorPath {
    samples: [(u64, Vec3); SAMPLES],
    len: usize,
    next: usize,
}

/// Where a hidden performer is expected, and how far from there they may plausibly be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// Expected floor position, stage space, metres.
    pub position_m: Vec3,
    /// One standard deviation of it, metres.
    pub uncertainty_m: f32,
}

impl FloorPath {
    /// Adds where the performer stood at `time_micros`.
    pub fn push(&mut self, time_micros: u64, position_m: Vec3) {
        self.samples[self.next] = (time_micros, position_m.with_y(0.0));
        self.next = (self.next + 1) % SAMPLES;
        self.len = (self.len + 1).min(SAMPLES);
    }

    /// The newest sample.
    pub fn last(&self) -> Option<(u64, Vec3)> {
        (self.len > 0).then(|| self.samples[(self.next + SAMPLES - 1) % SAMPLES])
    }

    /// Floor velocity by least squares over the recent samples, m/s; zero with too few.
    pub fn velocity_m_s(&self) -> Vec3 {
        let Some((newest_micros, _)) = self.last() else {
            return Vec3::ZERO;
        };
        let recent: Vec<(f32, Vec3)> = self.samples[..self.len]
            .iter()
            .map(|&(t, p)| (-(newest_micros.saturating_sub(t) as f32) * 1e-6, p))
            .filter(|&(age_s, _)| age_s >= -FIT_WINDOW_S)
            .collect();
        if recent.len() < MIN_FIT_SAMPLES {
            return Vec3::ZERO;
        }
        let n = recent.len() as f32;
        let mean_t = recent.iter().map(|r| r.0).sum::<f32>() / n;
        let mean_p = recent.iter().map(|r| r.1).sum::<Vec3>() / n;
        let (mut covariance, mut variance) = (Vec3::ZERO, 0.0);
        for &(t, p) in &recent {
            covariance += (p - mean_p) * (t - mean_t);
            variance += (t - mean_t) * (t - mean_t);
        }
        if variance <= f32::EPSILON {
            return Vec3::ZERO;
        }
        (covariance / variance).clamp_length_max(MAX_SPEED_M_S)
    }

    /// Where the performer should be `hidden_s` after the newest sample.
    pub fn predict(&self, hidden_s: f32) -> Option<Prediction> {
        let (_, last) = self.last()?;
        let hidden_s = hidden_s.max(0.0);
        Some(Prediction {
            position_m: last + self.velocity_m_s() * hidden_s.min(MAX_EXTRAPOLATION_S),
            uncertainty_m: UNCERTAINTY_BASE_M + UNCERTAINTY_GROWTH_M_S * hidden_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FRAME: u64 = 33_333;

    #[test]
    fn a_walker_is_predicted_on_along_their_line_and_a_stander_stays() {
        let mut walker = FloorPath::default();
        let mut stander = FloorPath::default();
        for i in 0..30u64 {
            let t = i * FRAME;
            // 0.8 m/s to the right with ±5 mm of alternating noise.
            let wobble = if i % 2 == 0 { 0.005 } else { -0.005 };
            walker.push(t, Vec3::new(0.8 * t as f32 * 1e-6 + wobble, 1.0, -3.0));
            stander.push(t, Vec3::new(1.0 + wobble, 0.9, -2.0 - wobble));
        }
        let v = walker.velocity_m_s();
        assert!((v - Vec3::new(0.8, 0.0, 0.0)).length() < 0.05, "{v}");
        let last_x = 0.8 * 29.0 * FRAME as f32 * 1e-6;
        let ahead = walker.predict(2.0).expect("a path");
        assert!(
            (ahead.position_m.x - (last_x + 1.6)).abs() < 0.1,
            "{ahead:?}"
        );
        assert_eq!(ahead.position_m.y, 0.0, "on the floor");
        // Long gone: the line is followed only so far, and the doubt keeps growing.
        let gone = walker.predict(10.0).expect("a path");
        assert!(
            (gone.position_m.x - (last_x + 2.4)).abs() < 0.15,
            "{gone:?}"
        );
        assert!(gone.uncertainty_m > ahead.uncertainty_m * 2.0);
        let still = stander.predict(2.0).expect("a path");
        assert!(
            still.position_m.distance(Vec3::new(1.0, 0.0, -2.0)) < 0.02,
            "{still:?}"
        );
    }

    #[test]
    fn a_jump_is_capped_at_a_human_speed_and_a_new_path_has_no_speed() {
        let mut path = FloorPath::default();
        path.push(0, Vec3::ZERO);
        assert_eq!(path.velocity_m_s(), Vec3::ZERO, "one sample");
        for i in 1..8u64 {
            // An outlier-like teleport of a metre a frame.
            path.push(i * FRAME, Vec3::new(i as f32, 0.0, 0.0));
        }
        assert!(path.velocity_m_s().length() <= MAX_SPEED_M_S + 1e-4);
        assert_eq!(FloorPath::default().predict(1.0), None);
    }
}
