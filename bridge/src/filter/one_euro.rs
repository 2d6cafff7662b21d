//! The One Euro filter for 3D points: a low-pass whose cutoff rises with speed (Casiez, Roussel,
//! Vogel, CHI 2012), in the vector form (one cutoff from the speed of the whole point).
//! The derivative is taken against the previous *filtered* value, as in the 2023 reference.

use glam::Vec3;
use shared::filter::OneEuroParams;

/// One joint's One Euro state.
#[derive(Clone, Debug, Default)]
pub struct OneEuro {
    last: Option<(Vec3, Vec3)>,
}

fn alpha(cutoff_hz: f32, dt_s: f32) -> f32 {
    let tau = 1.0 / (std::f32::consts::TAU * cutoff_hz);
    1.0 / (1.0 + tau / dt_s)
}

impl OneEuro {
    /// Filters one sample taken `dt_s` after the previous one; `softness` ≥ 1 divides the
    /// cutoffs (harder smoothing, for Inferred joints).
    pub fn apply(&mut self, raw: Vec3, dt_s: f32, params: &OneEuroParams, softness: f32) -> Vec3 {
        let Some((previous, previous_speed)) = self.last else {
            self.last = Some((raw, Vec3::ZERO));
            return raw;
        };
        let velocity = (raw - previous) / dt_s;
        let speed =
            previous_speed + (velocity - previous_speed) * alpha(params.derivative_cutoff_hz, dt_s);
        let cutoff = (params.min_cutoff_hz + params.beta_hz_per_m_s * speed.length()) / softness;
        let filtered = previous + (raw - previous) * alpha(cutoff, dt_s);
        self.last = Some((filtered, speed));
        filtered
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_passes_and_a_step_is_approached_smoothly() {
        let params = OneEuroParams::default();
        let mut filter = OneEuro::default();
        let dt = 1.0 / 30.0;
        assert_eq!(filter.apply(Vec3::ONE, dt, &params, 1.0), Vec3::ONE);
        assert_eq!(filter.apply(Vec3::ONE, dt, &params, 1.0), Vec3::ONE);
        let target = Vec3::new(2.0, 1.0, 1.0);
        let first = filter.apply(target, dt, &params, 1.0);
        assert!(first.x > 1.0 && first.x < 2.0);
        let mut x = first;
        for _ in 0..60 {
            let next = filter.apply(target, dt, &params, 1.0);
            assert!(next.x >= x.x - 1e-6, "monotonic");
            x = next;
        }
        assert!((x.x - 2.0).abs() < 1e-3);
    }

    #[test]
    fn softer_means_slower() {
        let params = OneEuroParams::default();
        let dt = 1.0 / 30.0;
        let mut normal = OneEuro::default();
        let mut soft = OneEuro::default();
        normal.apply(Vec3::ZERO, dt, &params, 1.0);
        soft.apply(Vec3::ZERO, dt, &params, 1.0);
        let a = normal.apply(Vec3::X, dt, &params, 1.0);
        let b = soft.apply(Vec3::X, dt, &params, 2.0);
        assert!(b.x < a.x);
    }
}
