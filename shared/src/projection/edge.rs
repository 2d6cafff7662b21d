//! Soft edges: where two projectors overlap, each one's picture fades out across the overlap so
//! that the two add up to one picture of even brightness.
//!
//! Light adds, signals do not: the ramp is made in linear light, where a projector's two halves
//! must sum to one across the overlap (ramp(t) + ramp(1 − t) = 1), then raised to 1/γ for the
//! signal, as the projector raises the signal to γ (Paul Bourke's edge-blending note, as
//! ofxProjectorBlend and the projectors' own soft-edge planes do).

use serde::{Deserialize, Serialize};

use super::ProjectionError;

/// One side's soft edge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SoftEdge {
    /// How far the ramp reaches in from this side, a fraction of the raster (0: no soft edge;
    /// at most half).
    pub width: f32,
    /// The ramp's shape: 1 a straight line in light, more an S that starts and ends flatter
    /// (Bourke's "blend power"). The two sides of an overlap must use the same.
    pub curve: f32,
    /// The projector's gamma, which the signal's ramp is corrected for (2.2 for most).
    pub gamma: f32,
}

impl Default for SoftEdge {
    fn default() -> Self {
        Self {
            width: 0.0,
            curve: 2.0,
            gamma: 2.2,
        }
    }
}

/// The ranges a soft edge's numbers must be in.
const WIDTH: std::ops::RangeInclusive<f32> = 0.0..=0.5;
const CURVE: std::ops::RangeInclusive<f32> = 1.0..=8.0;
const GAMMA: std::ops::RangeInclusive<f32> = 1.0..=3.0;

impl SoftEdge {
    /// Refuses numbers outside their ranges (NaN among them).
    pub fn validate(&self, side: &'static str) -> Result<(), ProjectionError> {
        for (what, value, range) in [
            ("width", self.width, WIDTH),
            ("curve", self.curve, CURVE),
            ("gamma", self.gamma, GAMMA),
        ] {
            if !range.contains(&value) {
                return Err(ProjectionError::SoftEdge {
                    side,
                    what,
                    value,
                    low: *range.start(),
                    high: *range.end(),
                });
            }
        }
        Ok(())
    }

    /// This side's share of the light at `distance` from it (a fraction of the raster): 0 at
    /// the edge, 1 past the ramp, and `light(d) + light(width − d) = 1` across the ramp.
    pub fn light(&self, distance: f32) -> f32 {
        if self.width <= 0.0 {
            return 1.0;
        }
        let t = (distance / self.width).clamp(0.0, 1.0);
        let p = self.curve;
        if t < 0.5 {
            0.5 * (2.0 * t).powf(p)
        } else {
            1.0 - 0.5 * (2.0 * (1.0 - t)).powf(p)
        }
    }

    /// What the signal is multiplied by at `distance`, so that the projector's light is
    /// [`SoftEdge::light`].
    pub fn signal(&self, distance: f32) -> f32 {
        self.light(distance).powf(1.0 / self.gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_overlapping_ramps_sum_to_one_in_light_whatever_their_curve() {
        for curve in [1.0, 2.0, 3.5] {
            let edge = SoftEdge {
                width: 0.2,
                curve,
                gamma: 2.2,
            };
            for i in 0..=100 {
                let d = 0.2 * i as f32 / 100.0;
                // The left projector's right edge and the right one's left edge: at a point of
                // the overlap one is `d` from its edge, the other `width − d`.
                let sum = edge.light(d) + edge.light(0.2 - d);
                assert!((sum - 1.0).abs() < 1e-5, "curve {curve}, d {d}: {sum}");
                // Through the projector's gamma the signals give the same light.
                let light = edge.signal(d).powf(edge.gamma) + edge.signal(0.2 - d).powf(edge.gamma);
                assert!((light - 1.0).abs() < 1e-4, "curve {curve}, d {d}: {light}");
            }
            assert_eq!(edge.light(0.0), 0.0);
            assert_eq!(edge.light(0.3), 1.0);
        }
        // No soft edge: full light everywhere.
        assert_eq!(SoftEdge::default().light(0.0), 1.0);
    }

    #[test]
    fn numbers_out_of_range_are_refused() {
        let nan = SoftEdge {
            width: f32::NAN,
            ..SoftEdge::default()
        };
        let said = nan.validate("left").expect_err("NaN").to_string();
        assert!(said.contains("left soft edge's width"), "{said}");
        let wide = SoftEdge {
            width: 0.8,
            ..SoftEdge::default()
        };
        assert!(wide.validate("top").is_err());
    }
}
