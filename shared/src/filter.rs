//! Filter settings: what the dashboard edits and the bridge applies, with their valid ranges.

use serde::{Deserialize, Serialize};

/// Which position filter smooths the joints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PositionFilterKind {
    /// Raw positions.
    None,
    /// The mean of the last n frames (the seed's filter, n = 5).
    MovingAverage,
    /// Holt double exponential smoothing with the Kinect SDK's jitter and deviation clamps.
    Holt,
    /// The One Euro filter: adaptive low-pass, little jitter at rest, little lag in motion.
    #[default]
    OneEuro,
}

/// Holt double exponential parameters (Kinect SDK `TransformSmoothParameters`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoltParams {
    /// 0..1: more smoothing, more lag.
    pub smoothing: f32,
    /// 0..1: how fast the trend follows the data.
    pub correction: f32,
    /// 0..3: frames predicted ahead.
    pub prediction: f32,
    /// Jumps below this are treated as jitter, metres.
    pub jitter_radius_m: f32,
    /// The output stays within this of the raw data, metres.
    pub max_deviation_radius_m: f32,
}

impl Default for HoltParams {
    /// The Kinect v2 sample's `KinectJointFilter` defaults.
    fn default() -> Self {
        Self {
            smoothing: 0.25,
            correction: 0.25,
            prediction: 0.25,
            jitter_radius_m: 0.03,
            max_deviation_radius_m: 0.05,
        }
    }
}

/// One Euro parameters (Casiez, Roussel, Vogel 2012), for positions in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OneEuroParams {
    /// Cutoff at rest, Hz: lower is less jitter.
    pub min_cutoff_hz: f32,
    /// How fast the cutoff rises with speed, Hz per m/s: higher is less lag.
    pub beta_hz_per_m_s: f32,
    /// Cutoff of the speed estimate, Hz.
    pub derivative_cutoff_hz: f32,
}

impl Default for OneEuroParams {
    /// Tuned on the Kinect-like 1 m/s ramp (see docs/BENCHMARKS.md): less jitter at rest than a
    /// 5-frame moving average, a fraction of its lag.
    fn default() -> Self {
        Self {
            min_cutoff_hz: 1.2,
            beta_hz_per_m_s: 6.0,
            derivative_cutoff_hz: 1.0,
        }
    }
}

/// Everything about smoothing, per show.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterSettings {
    /// The position filter.
    pub kind: PositionFilterKind,
    /// Frames averaged by the moving average, 1..=30.
    pub moving_average_frames: u8,
    /// Holt parameters.
    pub holt: HoltParams,
    /// One Euro parameters.
    pub one_euro: OneEuroParams,
    /// How much harder Inferred joints are smoothed, 1..=10 (cutoffs divided, radii multiplied).
    pub inferred_factor: f32,
    /// A joint that jumps farther than this in one frame and comes back is an outlier and is
    /// dropped, metres (0 = off).
    pub outlier_jump_m: f32,
}

impl Default for FilterSettings {
    fn default() -> Self {
        Self {
            kind: PositionFilterKind::OneEuro,
            moving_average_frames: 5,
            holt: HoltParams::default(),
            one_euro: OneEuroParams::default(),
            inferred_factor: 2.0,
            outlier_jump_m: 0.25,
        }
    }
}

impl FilterSettings {
    /// Checks every value against its range; the message names the first one out of range.
    pub fn validate(&self) -> Result<(), String> {
        fn check(name: &str, value: f32, min: f32, max: f32) -> Result<(), String> {
            if value.is_finite() && (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be between {min} and {max}, not {value}"
                ))
            }
        }
        if !(1..=30).contains(&self.moving_average_frames) {
            return Err(format!(
                "moving average frames must be between 1 and 30, not {}",
                self.moving_average_frames
            ));
        }
        check("Holt smoothing", self.holt.smoothing, 0.0, 0.99)?;
        check("Holt correction", self.holt.correction, 0.0, 1.0)?;
        check("Holt prediction", self.holt.prediction, 0.0, 3.0)?;
        check("Holt jitter radius", self.holt.jitter_radius_m, 0.0, 1.0)?;
        check(
            "Holt max deviation",
            self.holt.max_deviation_radius_m,
            0.0,
            1.0,
        )?;
        check(
            "One Euro min cutoff",
            self.one_euro.min_cutoff_hz,
            0.01,
            30.0,
        )?;
        check("One Euro beta", self.one_euro.beta_hz_per_m_s, 0.0, 100.0)?;
        check(
            "One Euro derivative cutoff",
            self.one_euro.derivative_cutoff_hz,
            0.01,
            30.0,
        )?;
        check("inferred factor", self.inferred_factor, 1.0, 10.0)?;
        check("outlier jump", self.outlier_jump_m, 0.0, 5.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_hostile_values_are_not() {
        assert_eq!(FilterSettings::default().validate(), Ok(()));
        let mut bad = FilterSettings::default();
        bad.one_euro.min_cutoff_hz = f32::NAN;
        assert!(bad.validate().unwrap_err().contains("min cutoff"));
        let mut bad = FilterSettings::default();
        bad.holt.smoothing = 1e30;
        assert!(bad.validate().is_err());
        let bad = FilterSettings {
            moving_average_frames: 0,
            ..FilterSettings::default()
        };
        assert!(bad.validate().is_err());
    }
}
