//! Masks: polygons on the projector's raster where no light goes (the proscenium, a set piece,
//! the audience), each with a feathered edge.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::{ProjectionError, check_point};

/// The most points a mask has (a curve drawn by hand is a few dozen).
pub const MAX_MASK_POINTS: usize = 256;

/// The widest feather, a fraction of the raster.
pub const MAX_FEATHER: f32 = 0.25;

/// A polygon (raster fractions, in order round its edge) whose inside gets no light, fading to
/// full light over `feather` outside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mask {
    /// Its corners' `[x, y]` on the raster, in order round its edge.
    pub points: Vec<[f32; 2]>,
    /// How far outside it the light fades back in, a fraction of the raster.
    pub feather: f32,
}

impl Mask {
    /// Refuses a mask of fewer than 3 or more than [`MAX_MASK_POINTS`] points, points that are
    /// not numbers or lie far out, a feather out of range, or edges that cross.
    pub fn validate(&self) -> Result<(), ProjectionError> {
        let count = self.points.len();
        if !(3..=MAX_MASK_POINTS).contains(&count) {
            return Err(ProjectionError::MaskPoints { count });
        }
        for (index, point) in self.points.iter().enumerate() {
            check_point(*point).map_err(|why| ProjectionError::MaskPoint { index, why })?;
        }
        if !(0.0..=MAX_FEATHER).contains(&self.feather) {
            return Err(ProjectionError::MaskFeather {
                feather: self.feather,
            });
        }
        let points = self.dpoints();
        let edge = |i: usize| (points[i], points[(i + 1) % count]);
        for i in 0..count {
            // Edges next to each other share a point; every other pair must not meet.
            for j in i + 2..count {
                if i == 0 && j == count - 1 {
                    continue;
                }
                if segments_cross(edge(i), edge(j)) {
                    return Err(ProjectionError::MaskCrosses);
                }
            }
        }
        Ok(())
    }

    fn dpoints(&self) -> Vec<DVec2> {
        self.points
            .iter()
            .map(|[x, y]| DVec2::new(f64::from(*x), f64::from(*y)))
            .collect()
    }

    /// How much light the mask lets through at `point`: 0 inside, 1 beyond the feather, a
    /// smooth ramp between.
    pub fn light(&self, point: DVec2) -> f64 {
        let points = self.dpoints();
        let n = points.len();
        let mut inside = false;
        let mut nearest = f64::INFINITY;
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            if (a.y > point.y) != (b.y > point.y)
                && point.x < a.x + (point.y - a.y) / (b.y - a.y) * (b.x - a.x)
            {
                inside = !inside;
            }
            nearest = nearest.min(distance_to_segment(point, a, b));
        }
        let feather = f64::from(self.feather);
        if inside {
            0.0
        } else if feather <= 0.0 || nearest >= feather {
            1.0
        } else {
            let t = nearest / feather;
            t * t * (3.0 - 2.0 * t)
        }
    }
}

fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).length()
}

/// Whether two segments cross or touch.
fn segments_cross((a, b): (DVec2, DVec2), (c, d): (DVec2, DVec2)) -> bool {
    let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(c, d, a), side(c, d, b));
    let (d3, d4) = (side(a, b, c), side(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: DVec2, q: DVec2, r: DVec2, s: f64| {
        s == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Mask {
        Mask {
            points: vec![[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]],
            feather: 0.05,
        }
    }

    #[test]
    fn no_light_inside_full_light_past_the_feather_and_a_smooth_ramp_between() {
        let mask = square();
        mask.validate().expect("valid");
        assert_eq!(mask.light(DVec2::splat(0.5)), 0.0);
        assert_eq!(mask.light(DVec2::new(0.9, 0.5)), 1.0);
        let ramp: Vec<f64> = (0..=10)
            .map(|i| mask.light(DVec2::new(0.6 + 0.005 * f64::from(i), 0.5)))
            .collect();
        assert!(ramp.windows(2).all(|w| w[1] > w[0]), "{ramp:?}");
        // Half way through the feather, half the light (the points are f32).
        assert!((ramp[5] - 0.5).abs() < 1e-5, "half way: {}", ramp[5]);
    }

    #[test]
    fn masks_with_too_many_points_crossing_edges_or_no_numbers_are_refused() {
        let many = Mask {
            points: vec![[0.5, 0.5]; 100_000],
            feather: 0.0,
        };
        let said = many.validate().expect_err("too many").to_string();
        assert!(
            said.contains("100000 points") && said.contains("256"),
            "{said}"
        );
        let bow_tie = Mask {
            points: vec![[0.4, 0.4], [0.6, 0.6], [0.6, 0.4], [0.4, 0.6]],
            feather: 0.0,
        };
        assert!(
            bow_tie
                .validate()
                .expect_err("crosses")
                .to_string()
                .contains("cross")
        );
        let mut nan = square();
        nan.points[2] = [0.6, f32::NAN];
        assert!(nan.validate().is_err());
        let mut feather = square();
        feather.feather = 2.0;
        assert!(feather.validate().is_err());
    }
}
