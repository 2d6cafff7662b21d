//! The 4-corner pin: the output's picture mapped by a homography onto four points of the
//! projector's raster (exact perspective: straight lines stay straight, which a bilinear warp
//! bends).
//!
//! Coordinates are fractions of the raster (or of the picture): x to the right, y down, (0, 0)
//! the top-left corner, (1, 1) the bottom-right one.

use glam::{DMat3, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::{ProjectionError, check_point};

/// The raster positions of the picture's four corners: top-left, top-right, bottom-right,
/// bottom-left (clockwise on the screen).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CornerPin {
    /// Each corner's `[x, y]` on the raster.
    pub corners: [[f32; 2]; 4],
}

impl Default for CornerPin {
    /// The picture filling the raster: no warp.
    fn default() -> Self {
        Self {
            corners: [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        }
    }
}

/// The smallest share of the raster a pinned picture may cover (a quarter of a percent: a
/// picture 5 % of the raster wide and high; smaller is a slip of the finger, not a setting).
pub const MIN_PIN_AREA: f64 = 0.0025;

impl CornerPin {
    /// Refuses corners that are not numbers, lie more than one raster beyond its edges, fold or
    /// cross the picture (the four must turn the same way: a convex quadrilateral), or make it
    /// vanishingly small.
    pub fn validate(&self) -> Result<(), ProjectionError> {
        for (index, corner) in self.corners.iter().enumerate() {
            check_point(*corner).map_err(|why| ProjectionError::Corner {
                corner: CORNER_NAMES[index],
                why,
            })?;
        }
        let points = self.points();
        let turns: Vec<f64> = (0..4)
            .map(|i| {
                let (a, b, c) = (points[i], points[(i + 1) % 4], points[(i + 2) % 4]);
                (b - a).perp_dot(c - b)
            })
            .collect();
        // Clockwise on a screen whose y runs down is a positive turn at every corner.
        if turns.iter().any(|turn| *turn <= 0.0) {
            return Err(ProjectionError::PinFolds);
        }
        let area = 0.5
            * (points[2] - points[0])
                .perp_dot(points[3] - points[1])
                .abs();
        if area < MIN_PIN_AREA {
            return Err(ProjectionError::PinTooSmall { area });
        }
        Ok(())
    }

    /// The corners as points.
    fn points(&self) -> [DVec2; 4] {
        self.corners
            .map(|[x, y]| DVec2::new(f64::from(x), f64::from(y)))
    }

    /// The homography from the picture's unit square to the raster: `(u, v)` of the picture
    /// lands at `raster_from_picture.map(u, v)`.
    pub fn raster_from_picture(&self) -> Homography {
        Homography::from_unit_square_to(self.points())
    }
}

/// The corners' names, as a refusal says them.
const CORNER_NAMES: [&str; 4] = ["top-left", "top-right", "bottom-right", "bottom-left"];

/// A plane-to-plane projective map, as a 3 × 3 matrix on homogeneous points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homography(pub DMat3);

impl Homography {
    /// The map of the unit square's corners (0, 0), (1, 0), (1, 1), (0, 1) onto `quad`, in
    /// closed form (Heckbert, "Fundamentals of Texture Mapping and Image Warping", 1989, §2.2.3).
    /// `quad` must be a convex quadrilateral ([`CornerPin::validate`]).
    pub fn from_unit_square_to(quad: [DVec2; 4]) -> Self {
        let [p0, p1, p2, p3] = quad;
        let d1 = p1 - p2;
        let d2 = p3 - p2;
        let d3 = p0 - p1 + p2 - p3;
        let det = d1.perp_dot(d2);
        // A parallelogram (d3 = 0) is affine: g = h = 0.
        let (g, h) = if d3.length_squared() < 1e-24 || det.abs() < 1e-24 {
            (0.0, 0.0)
        } else {
            (d3.perp_dot(d2) / det, d1.perp_dot(d3) / det)
        };
        let a = p1.x - p0.x + g * p1.x;
        let b = p3.x - p0.x + h * p3.x;
        let d = p1.y - p0.y + g * p1.y;
        let e = p3.y - p0.y + h * p3.y;
        Self(DMat3::from_cols(
            DVec3::new(a, d, g),
            DVec3::new(b, e, h),
            DVec3::new(p0.x, p0.y, 1.0),
        ))
    }

    /// Where `point` goes.
    pub fn map(&self, point: DVec2) -> DVec2 {
        let mapped = self.0 * point.extend(1.0);
        mapped.truncate() / mapped.z
    }

    /// The map back, where there is one (a valid pin always has one).
    pub fn inverse(&self) -> Option<Self> {
        let det = self.0.determinant();
        (det.is_finite() && det.abs() > 1e-18).then(|| Self(self.0.inverse()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pin(corners: [[f32; 2]; 4]) -> CornerPin {
        CornerPin { corners }
    }

    /// Where two lines through `a`–`b` and `c`–`d` cross.
    fn crossing(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> DVec2 {
        let t = (c - a).perp_dot(d - c) / (b - a).perp_dot(d - c);
        a + (b - a) * t
    }

    #[test]
    fn the_pin_maps_the_corners_and_the_centre_where_perspective_puts_them() {
        // A projector hung high and to the left: a keystoned, skewed picture.
        let pin = pin([[0.12, 0.05], [0.93, 0.18], [0.81, 0.97], [0.02, 0.78]]);
        pin.validate().expect("a convex pin");
        let h = pin.raster_from_picture();
        let raster = DVec2::new(1920.0, 1080.0);
        let unit = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        for (corner, (u, v)) in pin.points().iter().zip(unit) {
            let error = (h.map(DVec2::new(u, v)) - *corner) * raster;
            assert!(error.length() < 0.01, "corner off by {error} px");
        }
        // The picture's centre is where its diagonals cross, in perspective as on paper.
        let [p0, p1, p2, p3] = pin.points();
        let centre = crossing(p0, p2, p1, p3);
        let error = (h.map(DVec2::splat(0.5)) - centre) * raster;
        assert!(error.length() < 0.01, "centre off by {error} px");
        // And a straight line stays straight: the picture's middle row is a line on the raster.
        let row: Vec<DVec2> = (0..=10)
            .map(|i| h.map(DVec2::new(f64::from(i) / 10.0, 0.5)))
            .collect();
        for point in &row[1..10] {
            let off = (*point - row[0]).perp_dot((row[10] - row[0]).normalize());
            assert!((off * 1080.0).abs() < 1e-6, "{off}");
        }
        // The map back undoes it.
        let back = h.inverse().expect("invertible");
        let p = DVec2::new(0.3, 0.7);
        assert!((back.map(h.map(p)) - p).length() < 1e-12);
    }

    #[test]
    fn the_default_pin_is_the_identity_and_a_parallelogram_is_affine() {
        let h = CornerPin::default().raster_from_picture();
        assert_eq!(h.0, DMat3::IDENTITY);
        let sheared = pin([[0.1, 0.1], [0.9, 0.2], [0.9, 0.9], [0.1, 0.8]]);
        sheared.validate().expect("valid");
        let h = sheared.raster_from_picture();
        // Affine up to the corners' f32 rounding: no perspective term to speak of.
        let last_row = h.0.row(2);
        assert!(
            last_row.x.abs() < 1e-6 && last_row.y.abs() < 1e-6,
            "{last_row}"
        );
        assert!((h.map(DVec2::splat(0.5)) - DVec2::new(0.5, 0.5)).length() < 1e-6);
    }

    #[test]
    fn corners_that_fold_cross_vanish_or_are_not_numbers_are_refused_with_a_sentence() {
        let cases = [
            // Two corners swapped: the picture crosses itself (a bow tie).
            (
                pin([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]),
                "the picture would fold or cross itself",
            ),
            // A corner pulled inside: a dart, not convex.
            (
                pin([[0.0, 0.0], [1.0, 0.0], [0.4, 0.4], [0.0, 1.0]]),
                "the picture would fold or cross itself",
            ),
            // Counter-clockwise: the picture mirrored.
            (
                pin([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]),
                "the picture would fold or cross itself",
            ),
            (
                pin([[0.5, 0.5], [0.51, 0.5], [0.51, 0.51], [0.5, 0.51]]),
                "too small",
            ),
            (
                pin([[f32::NAN, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
                "top-left corner is not a number",
            ),
            (
                pin([[0.0, 0.0], [1.0, 0.0], [1.0, 7.0], [0.0, 1.0]]),
                "bottom-right corner is more than one raster beyond its edge",
            ),
        ];
        for (pin, said) in cases {
            let refused = pin.validate().expect_err("refused").to_string();
            assert!(refused.contains(said), "{refused:?} should say {said:?}");
        }
    }
}
