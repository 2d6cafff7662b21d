//! Test patterns: what a projector shows instead of the stage while it is set up.

use serde::{Deserialize, Serialize};

/// A picture for lining a projector up, drawn through the output's own pin, warp, edges and
/// masks, so that what is set is what is seen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TestPattern {
    /// A grid of squares with the output's name at its centre: straight lines show the pin,
    /// squares the aspect.
    Grid,
    /// Circles that must look round on the surface.
    Circles,
    /// A colour and a greyscale ramp, to match two projectors' trims.
    Ramps,
    /// Even grey with the soft edges' ramps in it: the overlap of two projectors must look as
    /// even as the rest.
    Blend,
}

impl TestPattern {
    /// Every pattern, in the dashboard's order.
    pub const ALL: [Self; 4] = [Self::Grid, Self::Circles, Self::Ramps, Self::Blend];

    /// A short lowercase name, for logs, keys and the stage's address.
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Circles => "circles",
            Self::Ramps => "ramps",
            Self::Blend => "blend",
        }
    }
}
