//! How one stage output's picture lands on its projector's raster: a 4-corner pin, an optional
//! grid warp on top, a soft edge per side for overlapping projectors, masks, and a brightness
//! and colour trim. Pure numbers and their checks; the stage draws them (one pass after the
//! scene), the dashboard sets them.
//!
//! Every position is a fraction of the projector's raster (or of the picture): x to the right,
//! y down, (0, 0) top-left, (1, 1) bottom-right, so a setting survives a change of resolution.

mod edge;
mod grid;
mod mask;
mod pattern;
mod pin;

pub use edge::SoftEdge;
pub use grid::{GRID_POINTS, GridWarp};
pub use mask::{MAX_FEATHER, MAX_MASK_POINTS, Mask};
pub use pattern::TestPattern;
pub use pin::{CornerPin, Homography, MIN_PIN_AREA};

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The most masks one output has.
pub const MAX_MASKS: usize = 16;

/// How far past the raster's edge a point may be set, in rasters (a picture may spill past the
/// edge; more is a mistake).
const REACH: f32 = 1.0;

/// One output's mapping onto its projector.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// Where the picture's corners land.
    pub pin: CornerPin,
    /// A finer warp on top of the pin, where a surface is not flat.
    pub grid: Option<GridWarp>,
    /// Top, right, bottom, left.
    pub edges: [SoftEdge; 4],
    /// Where no light goes.
    pub masks: Vec<Mask>,
    /// Brightness and colour.
    pub trim: Trim,
    /// Set up and not to be moved during the show (the dashboard refuses to drag it).
    pub locked: bool,
}

/// The sides' names, in the order of [`Projection::edges`].
const SIDES: [&str; 4] = ["top", "right", "bottom", "left"];

/// Brightness and colour per output, to match two projectors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trim {
    /// Multiplies the whole picture (0–2).
    pub brightness: f32,
    /// Multiplies red, green and blue (each 0–2).
    pub colour: [f32; 3],
    /// Light added where no soft edge falls (0–0.2): a projector's black is not black, so an
    /// overlap of two is brighter in the dark; lifting the rest to match hides the seam.
    pub black_lift: f32,
}

impl Default for Trim {
    fn default() -> Self {
        Self {
            brightness: 1.0,
            colour: [1.0; 3],
            black_lift: 0.0,
        }
    }
}

impl Projection {
    /// Checks every part; the first problem found, in words.
    pub fn validate(&self) -> Result<(), ProjectionError> {
        self.pin.validate()?;
        if let Some(grid) = &self.grid {
            grid.validate()?;
        }
        for (edge, side) in self.edges.iter().zip(SIDES) {
            edge.validate(side)?;
        }
        if self.masks.len() > MAX_MASKS {
            return Err(ProjectionError::TooManyMasks {
                count: self.masks.len(),
            });
        }
        for mask in &self.masks {
            mask.validate()?;
        }
        let Trim {
            brightness,
            colour,
            black_lift,
        } = self.trim;
        if !(0.0..=2.0).contains(&brightness) || !colour.iter().all(|c| (0.0..=2.0).contains(c)) {
            return Err(ProjectionError::Trim);
        }
        if !(0.0..=0.2).contains(&black_lift) {
            return Err(ProjectionError::BlackLift { black_lift });
        }
        Ok(())
    }

    /// Where the picture's point `uv` lands on the raster: through the grid, then the pin.
    pub fn raster_from_picture(&self, uv: DVec2) -> DVec2 {
        let pinned = self.grid.as_ref().map_or(uv, |grid| grid.map(uv));
        self.pin.raster_from_picture().map(pinned)
    }

    /// Whether it leaves the picture exactly as it is (the stage then skips its pass): corners
    /// at the raster's, no grid, no soft edge, no mask, no trim.
    pub fn is_identity(&self) -> bool {
        self.pin == CornerPin::default()
            && self.grid.is_none()
            && self.edges.iter().all(|e| e.width == 0.0)
            && self.masks.is_empty()
            && self.trim == Trim::default()
    }

    /// The same mapping with its lock as `other` has it: what an unlock or a lock changes.
    pub fn with_lock_of(&self, other: &Self) -> Self {
        Self {
            locked: other.locked,
            ..self.clone()
        }
    }
}

/// Why a projection setting is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProjectionError {
    /// A corner is not a number or far out.
    #[error("the {corner} corner {why}")]
    Corner {
        /// Which corner.
        corner: &'static str,
        /// What is wrong with it.
        why: PointProblem,
    },
    /// The corners fold, cross or mirror the picture.
    #[error(
        "the picture would fold or cross itself: the corners must go round it clockwise, \
         top-left, top-right, bottom-right, bottom-left, each turning the same way"
    )]
    PinFolds,
    /// The pinned picture is vanishingly small.
    #[error(
        "the pinned picture is too small ({:.2} % of the raster; at least {:.2} %)",
        area * 100.0,
        MIN_PIN_AREA * 100.0
    )]
    PinTooSmall {
        /// Its share of the raster.
        area: f64,
    },
    /// A grid outside 2–16 points each way.
    #[error("a grid warp has 2 to 16 points each way, not {columns} × {rows}")]
    GridSize {
        /// Points across asked for.
        columns: u16,
        /// Points down asked for.
        rows: u16,
    },
    /// A grid with another count of points than it says.
    #[error("the grid warp should have {expected} points, not {found}")]
    GridCount {
        /// Columns × rows.
        expected: usize,
        /// Points given.
        found: usize,
    },
    /// A grid point is not a number or far out.
    #[error("grid point {index} {why}")]
    GridPoint {
        /// Which point, row by row.
        index: usize,
        /// What is wrong with it.
        why: PointProblem,
    },
    /// A grid cell folds over.
    #[error("the grid warp folds the picture over at cell {column}, {row}")]
    GridFolds {
        /// The cell's column.
        column: u16,
        /// The cell's row.
        row: u16,
    },
    /// A soft edge's number out of its range.
    #[error("the {side} soft edge's {what} is {value}, not within {low} to {high}")]
    SoftEdge {
        /// Which side.
        side: &'static str,
        /// Which number.
        what: &'static str,
        /// Its value.
        value: f32,
        /// The lowest allowed.
        low: f32,
        /// The highest allowed.
        high: f32,
    },
    /// More masks than an output has.
    #[error("an output has at most {MAX_MASKS} masks, not {count}")]
    TooManyMasks {
        /// Masks given.
        count: usize,
    },
    /// A mask with too few or too many points.
    #[error("a mask has 3 to {MAX_MASK_POINTS} points, not {count} points")]
    MaskPoints {
        /// Points given.
        count: usize,
    },
    /// A mask point is not a number or far out.
    #[error("mask point {index} {why}")]
    MaskPoint {
        /// Which point.
        index: usize,
        /// What is wrong with it.
        why: PointProblem,
    },
    /// A feather out of range.
    #[error("a mask's feather is 0 to {MAX_FEATHER} of the raster, not {feather}")]
    MaskFeather {
        /// The feather given.
        feather: f32,
    },
    /// A mask whose edges cross.
    #[error("a mask's edges cross each other: draw its points in order round its edge")]
    MaskCrosses,
    /// A brightness or colour trim out of range.
    #[error("brightness and colour trims are 0 to 2")]
    Trim,
    /// A black level lift out of range.
    #[error("the black level lift is 0 to 0.2, not {black_lift}")]
    BlackLift {
        /// The lift given.
        black_lift: f32,
    },
}

/// What is wrong with one point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PointProblem {
    /// NaN or infinite.
    #[error("is not a number")]
    NotANumber,
    /// More than [`REACH`] rasters past the edge.
    #[error("is more than one raster beyond its edge")]
    TooFar,
}

/// Refuses a point that is not a number or lies more than [`REACH`] rasters past the edge.
fn check_point([x, y]: [f32; 2]) -> Result<(), PointProblem> {
    if !x.is_finite() || !y.is_finite() {
        return Err(PointProblem::NotANumber);
    }
    let range = -REACH..=1.0 + REACH;
    if range.contains(&x) && range.contains(&y) {
        Ok(())
    } else {
        Err(PointProblem::TooFar)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_changes_nothing_and_validates() {
        let projection = Projection::default();
        projection.validate().expect("valid");
        for uv in [DVec2::ZERO, DVec2::new(0.25, 0.8), DVec2::ONE] {
            assert_eq!(projection.raster_from_picture(uv), uv);
        }
    }

    #[test]
    fn a_bad_part_is_named_and_the_json_form_round_trips() {
        let mut projection = Projection {
            grid: Some(GridWarp::at_rest(3, 3).expect("in range")),
            masks: vec![Mask {
                points: vec![[0.0, 0.8], [1.0, 0.8], [1.0, 1.0], [0.0, 1.0]],
                feather: 0.02,
            }],
            ..Projection::default()
        };
        projection.edges[1].width = 0.15;
        projection.validate().expect("valid");
        let json = serde_json::to_string(&projection).expect("serializes");
        let back: Projection = serde_json::from_str(&json).expect("parses");
        assert_eq!(back, projection);
        projection.trim.black_lift = 0.5;
        assert!(
            projection
                .validate()
                .expect_err("lift")
                .to_string()
                .contains("0.2")
        );
        projection.trim.black_lift = 0.0;
        projection.masks = vec![projection.masks[0].clone(); MAX_MASKS + 1];
        assert!(projection.validate().is_err());
    }

    /// The example in docs/PROTOCOL.md reads, is valid, and says what the text says of it.
    #[test]
    fn the_documented_json_reads_and_is_valid() {
        let doc = include_str!("../../../docs/PROTOCOL.md");
        let section = doc
            .split("## An output's projection")
            .nth(1)
            .expect("the section");
        let json = section
            .split("```json")
            .nth(1)
            .and_then(|rest| rest.split("```").next())
            .expect("its example");
        let projection: Projection = serde_json::from_str(json).expect("the example reads");
        assert_eq!(projection.validate(), Ok(()));
        assert_eq!(projection.edges[1].width, 0.25);
        assert!(!projection.is_identity());
        assert!(Projection::default().is_identity());
    }
}
