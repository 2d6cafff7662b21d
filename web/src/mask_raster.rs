//! An output's masks as one small picture of the light they let through, over the projector's
//! raster: the stage samples it (filtered) under every pixel of the warped picture. Worked out
//! on the CPU when the masks change, not per pixel per frame: up to 16 masks of 256 points each
//! are too many edges for a fragment shader on WebGL2.

use glam::DVec2;
use shared::projection::Mask;

/// The raster picture's longer side, texels: a feather of 1 % of the raster is still 3 texels.
pub const MASK_TEXELS: u32 = 320;

/// The light every mask lets through, row by row from the top (0 none, 255 all), and the
/// picture's size: [`MASK_TEXELS`] on the raster's longer side, the other side to its aspect.
pub fn mask_light(masks: &[Mask], (raster_width, raster_height): (u32, u32)) -> MaskLight {
    let long = raster_width.max(raster_height).max(1);
    let scaled = |side: u32| (u64::from(side) * u64::from(MASK_TEXELS)).div_ceil(u64::from(long));
    let width = u32::try_from(scaled(raster_width))
        .unwrap_or(MASK_TEXELS)
        .max(1);
    let height = u32::try_from(scaled(raster_height))
        .unwrap_or(MASK_TEXELS)
        .max(1);
    let mut light = vec![1.0_f64; (width * height) as usize];
    for mask in masks {
        // Only texels within the mask's reach (its points and feather) can be darkened.
        let (low, high) = reach(mask);
        let first = |t: f64, n: u32| ((t * f64::from(n) - 0.5).floor().max(0.0)) as u32;
        let last = |t: f64, n: u32| ((t * f64::from(n) - 0.5).ceil().max(0.0) as u32).min(n - 1);
        for y in first(low.y, height)..=last(high.y, height) {
            for x in first(low.x, width)..=last(high.x, width) {
                let centre = DVec2::new(
                    (f64::from(x) + 0.5) / f64::from(width),
                    (f64::from(y) + 0.5) / f64::from(height),
                );
                light[(y * width + x) as usize] *= mask.light(centre);
            }
        }
    }
    MaskLight {
        width,
        height,
        texels: light
            .into_iter()
            .map(|l| (l.clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect(),
    }
}

/// The masks' light over the raster.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MaskLight {
    /// Texels across.
    pub width: u32,
    /// Texels down.
    pub height: u32,
    /// One byte per texel, row by row from the top.
    pub texels: Vec<u8>,
}

/// The corners of the box a mask can darken: its points' and its feather's.
fn reach(mask: &Mask) -> (DVec2, DVec2) {
    let feather = f64::from(mask.feather);
    let (mut low, mut high) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for [x, y] in &mask.points {
        let p = DVec2::new(f64::from(*x), f64::from(*y));
        low = low.min(p);
        high = high.max(p);
    }
    (
        (low - feather).clamp(DVec2::ZERO, DVec2::ONE),
        (high + feather).clamp(DVec2::ZERO, DVec2::ONE),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_light_inside_all_light_far_outside_and_a_ramp_over_the_feather() {
        let square = Mask {
            points: vec![[0.25, 0.25], [0.75, 0.25], [0.75, 0.75], [0.25, 0.75]],
            feather: 0.1,
        };
        let light = mask_light(std::slice::from_ref(&square), (1920, 1080));
        assert_eq!((light.width, light.height), (320, 180));
        let at = |x: f64, y: f64| {
            let (tx, ty) = ((x * 320.0) as u32, (y * 180.0) as u32);
            light.texels[(ty * 320 + tx) as usize]
        };
        assert_eq!(at(0.5, 0.5), 0);
        assert_eq!(at(0.05, 0.05), 255);
        assert_eq!(at(0.95, 0.5), 255);
        // Across the feather on the right, the light rises steadily.
        let ramp: Vec<u8> = (0..10)
            .map(|i| at(0.76 + 0.01 * f64::from(i), 0.5))
            .collect();
        assert!(ramp.windows(2).all(|w| w[0] <= w[1]), "{ramp:?}");
        assert!(ramp[0] < 20 && ramp[9] > 235, "{ramp:?}");
        // Each texel is the mask's own light at its centre.
        for (i, texel) in light.texels.iter().enumerate().step_by(97) {
            let (x, y) = (i as u32 % 320, i as u32 / 320);
            let centre = DVec2::new((f64::from(x) + 0.5) / 320.0, (f64::from(y) + 0.5) / 180.0);
            let want = (square.light(centre) * 255.0).round() as u8;
            assert_eq!(*texel, want, "texel {x}, {y}");
        }
    }

    #[test]
    fn overlapping_masks_multiply_and_a_tall_raster_keeps_its_aspect() {
        let half = |x0: f32, x1: f32| Mask {
            points: vec![[x0, 0.0], [x1, 0.0], [x1, 1.0], [x0, 1.0]],
            feather: 0.0,
        };
        let light = mask_light(&[half(0.0, 0.6), half(0.4, 1.0)], (1080, 1920));
        assert_eq!((light.width, light.height), (180, 320));
        assert!(light.texels.iter().all(|t| *t == 0));
        assert!(mask_light(&[], (640, 480)).texels.iter().all(|t| *t == 255));
    }
}
